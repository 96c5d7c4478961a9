"""The map format: parsing, located errors, formatting, loading by name and path."""

import re

import navexplain.planning.maps
import numpy as np
import pytest
from navexplain.planning import (
    CellKind,
    GridMap,
    MapError,
    UnknownMapError,
    bundled_map_names,
    format_map,
    load_map,
    parse_map,
)

TINY = 'layout = """\nS . x\n# L D\n"""\n'


def located(line, column, message, source="m.toml"):
    """A ``match`` pattern for a MapError at ``source:line:column``."""
    return "^" + re.escape(f"{source}:{line}:{column}: {message}")


# -- the happy path --------------------------------------------------------------------
def test_parse_tiny_map():
    grid_map = parse_map(TINY, "tiny.toml")
    assert grid_map.kinds.tolist() == [[3, 0, 1], [2, 5, 4]]
    assert grid_map.kinds.dtype == np.uint8
    assert (grid_map.start, grid_map.destination, grid_map.landmarks) == (0, 5, (4,))
    assert grid_map.name == "tiny"  # the file's stem when there is no name key
    assert grid_map.kind(2) is CellKind.CROWDED
    assert grid_map.place_name(4) == "the landmark"
    assert grid_map.place_name(1) is None


def test_parse_regions_and_names():
    text = TINY + '[regions]\nhighways = [0, 1]\n"main hall" = [4, 1]\n[names]\n"5" = "the dock"\n'
    grid_map = parse_map(text)
    assert dict(grid_map.regions) == {"highways": (0, 1), "main hall": (1, 4)}
    assert dict(grid_map.names) == {5: "the dock"}
    assert grid_map.place_name(5) == "the dock"
    assert grid_map.regions_of(1) == ("highways", "main hall")


@pytest.mark.parametrize("text", [
    'layout = """\nS . x\n# L D\n"""',
    "layout = '''\n  S . x\n  # L D\n'''",
    'layout = """S . x\n# L D"""',
    'layout = "S . x\\n# L D"',
    'layout = "S\\t.\\tx\\n#\\tL\\tD"',
    'layout = """\r\nS . x\r\n# L D\r\n"""',
    'layout = """\n\nS . x\n\n# L D\n\n"""',
], ids=["basic", "literal-indented", "same-line", "one-line-escapes", "tabs", "crlf",
        "blank-lines"])
def test_layout_forms_give_the_same_grid(text):
    assert parse_map(text).kinds.tolist() == [[3, 0, 1], [2, 5, 4]]


def test_layout_text_inside_another_string_is_not_taken_for_the_layout():
    text = "description = '''\nlayout = \"\"\"\nq q\n\"\"\"\n'''\n" + TINY
    grid_map = parse_map(text)
    assert grid_map.description.startswith('layout = """')
    assert grid_map.kinds.tolist() == [[3, 0, 1], [2, 5, 4]]


def test_layout_inside_a_table_is_not_the_layout():
    with pytest.raises(MapError, match=located(1, 1, "no 'layout' key")):
        parse_map('[regions]\nlayout = """\nS D\n"""\n', "m.toml")


# -- located errors --------------------------------------------------------------------
LAYOUT_ERRORS = {
    "unknown-symbol": ('layout = """\nS . ?\n. . D\n"""', 2, 5, "unknown cell symbol '?'"),
    "unknown-indented": ('layout = """\n    S . .\n    . q D\n"""', 3, 7,
                         "unknown cell symbol 'q'"),
    "unknown-same-line": ('layout = """S . q\n. . D\n"""', 1, 17, "unknown cell symbol 'q'"),
    "unknown-one-line": ('layout = "S . q D"', 1, 15, "unknown cell symbol 'q'"),
    "unknown-unicode": ('name = "café"\nlayout = """\nS é D\n"""', 3, 3,
                        "unknown cell symbol 'é'"),
    "unknown-crlf": ('layout = """\r\nS . D\r\n. Z .\r\n"""', 3, 3, "unknown cell symbol 'Z'"),
    "unknown-tabs": ('layout = """\nS\t.\tD\n.\t.\tq\n"""', 3, 5, "unknown cell symbol 'q'"),
    "glued": ('layout = """\nS .. .\n. . D\n"""', 2, 3,
              "cells are single symbols separated by spaces, got '..'"),
    "ragged-long": ('layout = """\nS . .\n. . D .\n"""', 3, 7,
                    "row 2 has 4 cells but row 1 has 3; all rows must be the same length"),
    "ragged-short": ('layout = """\n  S . .\n  . D\n"""', 3, 6,
                     "row 2 has 2 cells but row 1 has 3"),
    "no-start": ('name = "a"\n  layout = """\n. . .\n. . D\n"""', 2, 3,
                 "the layout has no start 'S'; put exactly one in it"),
    "two-starts": ('layout = """\nS . S\n. . D\n"""', 2, 5,
                   "a second start 'S' (the first is at row 1, column 1 of the layout)"),
    "no-destination": ('layout = """\nS . .\n. . .\n"""', 1, 1,
                       "the layout has no destination 'D'"),
    "two-destinations": ('layout = """\nS . D\n. D .\n"""', 3, 3,
                         "a second destination 'D' (the first is at row 1, column 3"),
    "empty-layout": ('name = "a"\nlayout = """\n\n  \n"""', 2, 1, "the layout has no rows"),
    "empty-string": ('layout = ""', 1, 1, "the layout has no rows"),
}


@pytest.mark.parametrize("text, line, column, message", LAYOUT_ERRORS.values(),
                         ids=LAYOUT_ERRORS.keys())
def test_layout_errors_are_located(text, line, column, message):
    with pytest.raises(MapError, match=located(line, column, message)) as caught:
        parse_map(text, "m.toml")
    assert (caught.value.source, caught.value.line, caught.value.column) == ("m.toml", line,
                                                                            column)


DOCUMENT_ERRORS = {
    "no-layout": ('name = "a"', 1, 1, "no 'layout' key: add layout = \"\"\""),
    "empty-file": ("", 1, 1, "no 'layout' key"),
    "not-toml": ('layout = "S D"\nname = "a" "b"', 2, 12, "not valid TOML: Expected newline"),
    "not-toml-at-end": ('layout = """\nS . D\n"""\nname = ', 4, 8,
                        "not valid TOML: Invalid value"),
    "unterminated-layout": ('layout = """\nS . D\n', 3, 1,
                            "not valid TOML: Unterminated string"),
    "unknown-key-suggests": ('layout = "S D"\nlayuot = "S D"', 2, 1,
                             "unknown key 'layuot'; did you mean 'layout'?"),
    "unknown-key-lists": ('layout = "S D"\n\ncolour = 3', 3, 1,
                          "unknown key 'colour'; the keys are name, description, layout, "
                          "regions, names"),
    "unknown-table": ('layout = "S D"\n[region]\nhighways = [0]', 2, 1,
                      "unknown key 'region'; did you mean 'regions'?"),
    "name-type": ('name = 3\nlayout = "S D"', 1, 8, "'name' must be a string, got a number (3)"),
    "description-type": ('layout = "S D"\ndescription = true', 2, 15,
                         "'description' must be a string, got a boolean (true)"),
    "layout-type": ('layout = ["S D"]', 1, 10, "'layout' must be a string, got an array"),
    "regions-type": ('layout = "S D"\nregions = [1]', 2, 11,
                     "'regions' must be a table: [regions], got an array"),
    "names-type": ('layout = "S D"\nnames = "x"', 2, 9,
                   "'names' must be a table: [names], got a string (\"x\")"),
}


@pytest.mark.parametrize("text, line, column, message", DOCUMENT_ERRORS.values(),
                         ids=DOCUMENT_ERRORS.keys())
def test_document_errors_are_located(text, line, column, message):
    with pytest.raises(MapError, match=located(line, column, message)):
        parse_map(text, "m.toml")


TABLE_ERRORS = {
    "region-not-array": ("[regions]\nhighways = 3", 6, 12,
                         "region 'highways' must be an array of cell ids such as [0, 1, 2], "
                         "got a number (3)"),
    "region-blocked-cell": ("[regions]\nhighways = [0,\n   3]", 7, 4,
                            "region 'highways': cell 3 (row 2, column 1) is an obstacle"),
    "region-missing-cell": ("[regions]\nalleyways = [0, 1]\nhighways = [1, 6]", 7, 16,
                            "region 'highways': cell 6 is not on this 2x3 map (cells 0 to 5)"),
    "region-negative-cell": ("[regions]\nhighways = [-1]", 6, 13,
                             "region 'highways': cell -1 is not on this 2x3 map"),
    "region-not-integer": ('[regions]\n"main hall" = [0, "a"]', 6, 19,
                           "region 'main hall': cell ids are whole numbers from 0 to 5, got a "
                           'string ("a")'),
    "region-float": ("[regions]\nhighways = [1.0]", 6, 13,
                     "region 'highways': cell ids are whole numbers from 0 to 5, got a number"),
    "region-repeated-cell": ("[regions]\nhighways = [0, 1, 0]", 6, 19,
                             "region 'highways': cell 0 is listed twice"),
    "region-empty-name": ('[regions]\n"" = [0]', 6, 1, "a region needs a name"),
    "region-dotted": ("regions.highways = [0, 9]", 5, 24,
                      "region 'highways': cell 9 is not on this 2x3 map"),
    "region-inline-table": ("regions = {alleyways = [0], highways = [0, 9]}", 5, 44,
                            "region 'highways': cell 9 is not on this 2x3 map"),
    "name-blocked-cell": ('[names]\n"3" = "the wall"', 6, 1,
                          "names '3': cell 3 (row 2, column 1) is an obstacle"),
    "name-missing-cell": ('[names]\n"1" = "the hall"\n  "60" = "the moon"', 7, 3,
                          "names '60': cell 60 is not on this 2x3 map"),
    "name-cell-twice": ('[names]\n"1" = "the hall"\n"01" = "the hallway"', 7, 1,
                        "names '01': cell 1 is already named"),
    "name-bad-key": ('[names]\nkitchen = "the kitchen"', 6, 1,
                     "names: keys are cell ids such as \"12\", got 'kitchen'"),
    "name-not-string": ('[names]\n"1" = 5', 6, 7,
                        "names: the name of cell 1 must be a non-empty string, got a number (5)"),
    "name-blank": ('[names]\n"1" = "  "', 6, 7, "names: the name of cell 1 must be a non-empty"),
    "name-repeated": ('[names]\n"1" = "the hall"\n"2" = "the hall"', 7, 7,
                      "names: 'the hall' already names cell 1; each place name must be unique"),
}


@pytest.mark.parametrize("table, line, column, message", TABLE_ERRORS.values(),
                         ids=TABLE_ERRORS.keys())
def test_region_and_name_errors_are_located(table, line, column, message):
    with pytest.raises(MapError, match=located(line, column, message)):
        parse_map(TINY + table, "m.toml")


# -- files -----------------------------------------------------------------------------
def write(folder, name, data):
    path = folder / name
    path.write_bytes(data)
    return path


def test_nul_bytes_are_located(tmp_path):
    path = write(tmp_path, "nul.toml", b'name = "a"\nlay\x00out = "S D"\n')
    with pytest.raises(MapError, match=located(2, 4, "not a text file (it contains NUL bytes)",
                                               str(path))):
        load_map(path)


def test_binary_file_is_not_a_map(tmp_path):
    path = write(tmp_path, "image.toml", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    with pytest.raises(MapError, match=located(3, 1, "not a text file", str(path))):
        load_map(path)


def test_bad_utf8_is_located_in_characters(tmp_path):
    path = write(tmp_path, "latin1.toml", 'layout = "S D"\nname = "déjà"\n'.encode()
                 .replace("à".encode(), b"\xe0"))
    with pytest.raises(MapError, match=located(2, 12, "not UTF-8 text (byte 0xe0)", str(path))):
        load_map(path)


def test_file_errors_name_the_file(tmp_path):
    path = write(tmp_path, "bad.toml", b'layout = """\nS . D\n. . #\n. ? .\n"""\n')
    with pytest.raises(MapError, match=located(4, 3, "unknown cell symbol '?'", str(path))):
        load_map(str(path))


def test_byte_order_mark_is_accepted(tmp_path):
    path = write(tmp_path, "bom.toml", b'\xef\xbb\xbflayout = "S D"\n')
    assert load_map(path).kinds.tolist() == [[3, 4]]


def test_folder_is_not_a_map(tmp_path):
    with pytest.raises(MapError, match=f"^{re.escape(str(tmp_path))}: is a folder, not a map "
                                       "file; give a .toml map file or a bundled map's name"):
        load_map(tmp_path)


def test_oversized_file_is_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(navexplain.planning.maps, "MAX_MAP_BYTES", 2**20)
    path = write(tmp_path, "huge.toml", b"#" * (3 * 2**20))
    with pytest.raises(MapError, match=re.escape(f"{path}: the file is 3 MB; maps are limited "
                                                 "to 1 MB")):
        load_map(path)


def test_unknown_name_suggests_bundled_maps():
    names = ", ".join(bundled_map_names())
    with pytest.raises(UnknownMapError, match=re.escape(
            f"no map file or bundled map named 'papr'; did you mean 'paper'? the bundled maps "
            f"are {names}")):
        load_map("papr")


def test_missing_file_lists_bundled_maps(tmp_path):
    missing = tmp_path / "nowhere.toml"
    with pytest.raises(UnknownMapError, match=re.escape(f"no such map file '{missing}'; the "
                                                        "bundled maps are hospital, office")):
        load_map(missing)


def test_load_map_by_name_and_by_path(tmp_path):
    by_name = load_map("paper")
    assert by_name.source == "paper.toml"
    assert by_name.kinds.shape == (5, 5)
    path = write(tmp_path, "copy.toml", format_map(by_name).encode())
    by_path = load_map(path)
    assert by_path == by_name
    assert by_path.source == str(path)


def test_an_existing_path_wins_over_a_bundled_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "paper", b'name = "mine"\nlayout = "S . D"\n')
    assert load_map("paper").name == "mine"


def test_bundled_names_are_sorted_and_include_paper():
    names = bundled_map_names()
    assert names == tuple(sorted(names))
    assert {"paper", "warehouse", "office", "hospital"} <= set(names)


# -- formatting ------------------------------------------------------------------------
def test_format_writes_the_documented_form():
    grid_map = parse_map(TINY + '[regions]\nhighways = [1, 0]\n[names]\n"5" = "the dock"\n')
    assert format_map(grid_map) == (
        "layout = '''\nS . x\n# L D\n'''\n\n[regions]\nhighways = [0, 1]\n\n"
        '[names]\n"5" = "the dock"\n')


@pytest.mark.parametrize("place", ['the "quoted" hall', "l'atelier", "café Ünïcode ✓",
                                   "back\\slash", "'''", '"""'])
@pytest.mark.parametrize("description", ["plain", "tab\there", "line\nbreak", "del\x7fchar",
                                         "bell\x07"])
def test_format_round_trips_awkward_strings(place, description):
    grid_map = GridMap(np.array([[3, 0, 4]]), name=place, description=description,
                       regions={place: (1,), "a.b": (0,), "with space": (2,), "Ω": (1,)},
                       names={1: place})
    assert parse_map(format_map(grid_map)) == grid_map


@pytest.mark.parametrize("control", ["tab\there", "line\nbreak", "del\x7fchar", "bell\x07",
                                     "ansi \x1b[31mred", "bidi \u202eevil",
                                     "separator\u2028line"])
@pytest.mark.parametrize("where", ["name", "region", "place"])
def test_control_characters_in_names_are_refused(control, where):
    grid_map = GridMap(np.array([[3, 0, 4]]), name=control if where == "name" else "m",
                       regions={control if where == "region" else "r": (1,)},
                       names={1: control if where == "place" else "the hall"})
    with pytest.raises(MapError, match=r"holds a control character .*; names are one line of "
                                       "printable text"):
        parse_map(format_map(grid_map))


def test_format_round_trips_every_bundled_map():
    for name in bundled_map_names():
        grid_map = load_map(name)
        assert parse_map(format_map(grid_map)) == grid_map, name


def test_large_map_round_trips():
    rng = np.random.default_rng(7)
    kinds = rng.choice([0, 1, 2, 5], size=(300, 400), p=[0.6, 0.1, 0.25, 0.05]).astype(np.uint8)
    kinds[0, 0], kinds[-1, -1] = CellKind.START, CellKind.DESTINATION
    grid_map = GridMap(kinds, name="big")
    assert parse_map(format_map(grid_map)) == grid_map


# -- the map object --------------------------------------------------------------------
@pytest.mark.parametrize("kinds, message", [
    ([[3, 0, 0]], "a map has exactly one destination, this one has 0"),
    ([[3, 3, 4]], "a map has exactly one start, this one has 2"),
    ([[3, 9, 4]], "unknown cell code 9"),
    ([3, 4], r"a map is a non-empty 2-D grid, got an array of shape \(2,\)"),
])
def test_grid_map_checks_its_grid(kinds, message):
    with pytest.raises(MapError, match=message):
        GridMap(np.array(kinds))


def test_grid_map_checks_region_and_name_cells():
    with pytest.raises(MapError, match="region 'walls': cell 1 is not a free cell of this 1x3"):
        GridMap(np.array([[3, 2, 4]]), regions={"walls": (1,)})
    with pytest.raises(MapError, match="names: cell 7 is not a free cell"):
        GridMap(np.array([[3, 0, 4]]), names={7: "nowhere"})


def test_grid_map_is_immutable_and_compares_by_content():
    grid_map = parse_map(TINY)
    with pytest.raises(ValueError, match="read-only"):
        grid_map.kinds[0, 0] = 0
    assert grid_map == parse_map(TINY)
    assert grid_map != grid_map.with_obstacle(1)


def test_with_obstacle_blocks_a_cell_and_drops_it_from_regions_and_names():
    grid_map = parse_map(TINY + '[regions]\nhighways = [0, 1]\n[names]\n"1" = "the hall"\n')
    blocked = grid_map.with_obstacle(1)
    assert blocked.kind(1) is CellKind.OBSTACLE
    assert dict(blocked.regions) == {"highways": (0,)}
    assert dict(blocked.names) == {}
    with pytest.raises(MapError, match="cell 0 is the start; it cannot be blocked"):
        grid_map.with_obstacle(0)
    with pytest.raises(MapError, match="cell 9 is not on this 2x3 map"):
        grid_map.with_obstacle(9)


def test_several_landmarks_are_numbered():
    grid_map = parse_map('layout = "S L L D"')
    assert [grid_map.place_name(c) for c in range(4)] == [
        "the start", "landmark 1", "landmark 2", "the destination"]
