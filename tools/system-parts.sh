#!/bin/sh
# Install the system parts named on the command line, each only when it is missing.
#
#   tools/system-parts.sh gl fonts            # what the demo needs
#   tools/system-parts.sh jack gl fonts node  # what the tests need
#
# A part is present when its command or library is found; a missing one is installed with
# apt-get where we are root on Debian/Ubuntu. A part that cannot be installed is reported in
# one line and never stops the run (exit status 0): the tests that need it skip and say why.
#
# parts:  jack   a JACK server (jackd) for real virtual MIDI ports        Debian: jackd2
#         gl     Mesa's EGL and llvmpipe for headless OpenGL              Debian: libegl1 libgl1 libgl1-mesa-dri
#         fonts  the HUD's font                                           Debian: fontconfig libfreetype6 fonts-dejavu-core
#         node   Node.js and npm for Khronos's glTF validator             Debian: nodejs npm (npm only without an npm command)
#         osc    liblo's oscdump and oscsend                              Debian: liblo-tools
#         blender the X11 and GL libraries Blender's bpy module loads       Debian: libx11-6 libxrender1 libxfixes3 libxi6 libxkbcommon0 libsm6 libxt6 libgl1 libopengl0
#         xvfb   a virtual X server, to open the real window in tests        Debian: xvfb xauth
set -u

present() {
  case "$1" in
    jack)  command -v jackd >/dev/null 2>&1 ;;
    gl)    ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1' &&
           ldconfig -p 2>/dev/null | grep -q 'libGL.so.1' &&
           for dri in /usr/lib/*/dri/swrast_dri.so /usr/lib/dri/swrast_dri.so; do
             [ -e "$dri" ] && return 0
           done; return 1 ;;
    fonts) fc-list 2>/dev/null | grep -q DejaVuSans ;;
    node)  command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 ;;
    osc)   command -v oscdump >/dev/null 2>&1 && command -v oscsend >/dev/null 2>&1 ;;
    blender) for lib in libX11.so.6 libXrender.so.1 libXfixes.so.3 libXi.so.6 \
                        libxkbcommon.so.0 libSM.so.6 libXt.so.6 libGL.so.1 libOpenGL.so.0; do
               ldconfig -p 2>/dev/null | grep -q "$lib" || return 1
             done ;;
    xvfb)  command -v Xvfb >/dev/null 2>&1 && command -v xvfb-run >/dev/null 2>&1 ;;
    *)     echo "system-parts: unknown part $1" >&2; return 0 ;;
  esac
}

packages() {
  case "$1" in
    jack)  echo jackd2 ;;
    gl)    echo libegl1 libgl1 libgl1-mesa-dri ;;
    fonts) echo fontconfig libfreetype6 fonts-dejavu-core ;;
    # NodeSource's nodejs carries npm and conflicts with Debian's npm package: ask for npm
    # only where no npm command exists, and for nodejs only where no node command exists.
    node)  command -v node >/dev/null 2>&1 || printf 'nodejs '
           command -v npm >/dev/null 2>&1 || printf 'npm'
           echo ;;
    osc)   echo liblo-tools ;;
    blender) echo libx11-6 libxrender1 libxfixes3 libxi6 libxkbcommon0 libsm6 libxt6 libgl1 libopengl0 ;;
    xvfb)  echo xvfb xauth ;;
  esac
}

can_install() { [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; }

updated=no
apt_install() {
  # try without a fresh package list first (fast, offline-friendly), then with one
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "$@" \
    >/dev/null 2>&1 && return 0
  if [ "$updated" = no ]; then
    apt-get update -q >/dev/null 2>&1
    updated=yes
  fi
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "$@" \
    >/dev/null 2>&1
}

for part in "$@"; do
  present "$part" && continue
  pkgs=$(packages "$part")
  if ! can_install; then
    echo "note: $part is missing and there is no root/apt-get to install it" \
         "(apt-get install $pkgs): the tests that need it will skip"
  elif apt_install $pkgs && present "$part"; then
    echo "installed $part ($pkgs)"
  else
    echo "note: could not install $part (apt-get install $pkgs): the tests that need it will skip"
  fi
done
exit 0
