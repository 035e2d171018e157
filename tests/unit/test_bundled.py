"""Where the bundled files are found, and what a name or a path given by a user means
(``formats.bundled``). The tests run against the source tree; the installed wheel is
tested in ``tests/integration/test_wheel_install.py``."""

from __future__ import annotations

from pathlib import Path

import pytest

from rhycap_live.app import load_phrases
from rhycap_live.formats import bundled
from rhycap_live.formats.bundled import MAPPING, PLAY, SESSION, STAGE, Kind
from rhycap_live.formats.errors import (
    MappingError,
    MidiFileError,
    PlayError,
    StageError,
    UserInputError,
)
from rhycap_live.formats.mapping import default_mapping, parse_mapping

REPO = Path(__file__).resolve().parents[2]
NAMES = {
    MAPPING: ("alesis_nitro", "general_midi", "roland_td17", "roland_td27", "yamaha_dtx"),
    PLAY: ("greeting_the_greens", "lion_awakes", "procession", "sneaking_lion"),
    STAGE: ("courtyard", "maze", "temple", "troupe"),
    SESSION: ("courtyard_jam",),
}
KINDS = list(NAMES)


@pytest.fixture
def elsewhere(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An empty working folder outside the source tree."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_source_tree_is_the_root_of_an_uninstalled_package() -> None:
    assert bundled.root() == REPO
    assert bundled.folder(STAGE) == REPO / "plays" / "stages"
    assert bundled.folder(SESSION) == REPO / "sessions"


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_the_bundled_names_of_each_kind(kind: Kind) -> None:
    assert bundled.bundled_names(kind) == NAMES[kind]


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_a_bare_name_is_the_bundled_file(kind: Kind, elsewhere: Path) -> None:
    for name in NAMES[kind]:
        path = REPO / kind.folder / f"{name}{kind.suffix}"
        assert bundled.resolve(kind, name) == path
        assert bundled.resolve(kind, f"{name}{kind.suffix}") == path
        assert bundled.resolve(kind, Path(name)) == path
        assert bundled.bundled_file(kind, name) == path


def test_a_source_tree_path_names_the_bundled_file_from_any_folder(elsewhere: Path) -> None:
    assert bundled.resolve(PLAY, "plays/sneaking_lion.toml") == REPO / "plays/sneaking_lion.toml"
    assert bundled.resolve(STAGE, "plays/stages/courtyard.toml") == (
        REPO / "plays/stages/courtyard.toml"
    )
    assert bundled.resolve(MAPPING, "mappings/roland_td17") == REPO / "mappings/roland_td17.toml"


def test_an_existing_file_wins_over_a_bundled_name(elsewhere: Path) -> None:
    (elsewhere / "sneaking_lion.toml").write_text("mine")
    (elsewhere / "plays").mkdir()
    (elsewhere / "plays" / "procession.toml").write_text("mine too")
    assert bundled.resolve(PLAY, "sneaking_lion.toml") == Path("sneaking_lion.toml")
    assert bundled.resolve(PLAY, "plays/procession.toml") == Path("plays/procession.toml")
    # no file called plain "sneaking_lion" here: the name is the bundled play
    assert bundled.resolve(PLAY, "sneaking_lion") == REPO / "plays/sneaking_lion.toml"
    # a folder does not hide a bundled name, and is itself given back (for its loader)
    (elsewhere / "lion_awakes").mkdir()
    assert bundled.resolve(PLAY, "lion_awakes") == REPO / "plays/lion_awakes.toml"
    assert bundled.resolve(PLAY, "plays") == Path("plays")


@pytest.mark.parametrize(
    ("kind", "given"),
    [
        (PLAY, "sneaking_lyon"),
        (PLAY, "mappings/sneaking_lion.toml"),  # a bundled name, but in another kind's folder
        (STAGE, "plays/courtyard.toml"),
        (STAGE, "sneaking_lion"),  # a play is not a stage
        (MAPPING, "/nowhere/roland_td17.toml"),  # an absolute path means that file only
        (MAPPING, "kits/roland_td17.toml"),
        (SESSION, "courtyard_jam.toml"),  # the wrong suffix
    ],
)
def test_a_name_that_matches_nothing_lists_the_bundled_ones(
    kind: Kind, given: str, elsewhere: Path
) -> None:
    errors = {MAPPING: MappingError, PLAY: PlayError, STAGE: StageError, SESSION: MidiFileError}
    with pytest.raises(UserInputError) as info:
        bundled.resolve(kind, given)
    assert type(info.value) is errors[kind]
    assert info.value.file == given
    listing = ", ".join(NAMES[kind])
    assert info.value.reason == (
        f"no such file, nor a bundled {kind.name} of that name (bundled {kind.name}s: {listing})"
    )


def test_an_unknown_bundled_file_lists_the_bundled_ones() -> None:
    with pytest.raises(StageError) as info:
        bundled.bundled_file(STAGE, "garden")
    assert str(info.value) == (
        "garden: no bundled stage of that name (bundled stages: courtyard, maze, temple, troupe)"
    )


def test_without_the_bundled_files_the_message_says_they_are_missing(
    monkeypatch: pytest.MonkeyPatch, elsewhere: Path
) -> None:
    monkeypatch.setattr(bundled, "root", lambda: None)
    assert bundled.bundled_names(PLAY) == ()
    with pytest.raises(PlayError, match=r"the bundled plays are missing: .* plays/ folder"):
        bundled.resolve(PLAY, "sneaking_lion")
    with pytest.raises(MappingError) as info:
        default_mapping()
    assert info.value.file == "general_midi"
    assert "the bundled mappings are missing" in info.value.reason


def test_phrase_pads_find_bundled_plays_from_any_folder(elsewhere: Path) -> None:
    text = '[notes]\n52 = "phrase plays/lion_awakes.toml"\n55 = "phrase sneaking_lion"\n'
    text += '57 = "phrase plays/no_such.toml"\n'
    phrases = load_phrases(parse_mapping(text, "kit.toml"))
    awakes, sneaking = phrases["plays/lion_awakes.toml"], phrases["sneaking_lion"]
    assert not isinstance(awakes, str) and awakes.source == str(REPO / "plays/lion_awakes.toml")
    assert not isinstance(sneaking, str) and sneaking.title
    missing = phrases["plays/no_such.toml"]
    assert isinstance(missing, str) and missing.startswith("plays/no_such.toml: no such file")
