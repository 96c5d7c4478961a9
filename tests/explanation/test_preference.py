import pytest
from hypothesis import given
from hypothesis import strategies as st
from navexplain.explanation import (
    Corpus,
    Locality,
    LocalityKind,
    Preference,
    PreferenceError,
    Specificity,
)
from navexplain.planning import Objective, load_map


@pytest.fixture(scope="module")
def office():
    return load_map("office")


def test_defaults_are_the_spec_defaults():
    assert Preference.parse() == Preference(Objective.SHORTEST, Locality(), Specificity.ALL,
                                            Corpus.CONCRETE)
    assert str(Preference()) == "(shortest, global, all, concrete)"


def test_paper_preference_to_dict(paper_map):
    preference = Preference.parse("shortest", "segment:landmark-destination", "all", "concrete",
                                  grid_map=paper_map)
    assert preference.to_dict() == {"objective": "shortest",
                                    "locality": "segment:landmark-destination",
                                    "specificity": "all", "corpus": "concrete"}
    assert Preference.parse(**preference.to_dict()) == preference


def test_locality_spellings_are_normalised():
    locality = Locality.parse("Segment: The Landmark - Destination")
    assert (locality.kind, locality.start, locality.end) == (LocalityKind.SEGMENT, "landmark",
                                                              "destination")
    assert str(Locality.parse("position:12")) == "position:12"
    assert str(Locality.parse("region:highways")) == "region:highways"


def test_unknown_region_lists_the_regions(office):
    with pytest.raises(PreferenceError,
                       match=r"^unknown region 'highway'; this map has: highways, alleyways, "
                             r"atrium$"):
        Preference.parse(locality="region:highway", grid_map=office)


def test_map_without_regions_says_so(paper_map):
    with pytest.raises(PreferenceError, match="this map has no regions"):
        Preference.parse(locality="region:highways", grid_map=paper_map)


def test_unknown_place_suggests_the_nearest(paper_map):
    with pytest.raises(PreferenceError, match=r"unknown place 'landmrk'; did you mean 'landmark'"):
        Preference.parse(locality="segment:landmrk-destination", grid_map=paper_map)


def test_place_names_from_the_names_table(office):
    preference = Preference.parse(locality="segment:lobby-coffee bar", grid_map=office)
    assert str(preference.locality) == "segment:lobby-coffee bar"
    # a place name with a hyphen in it still splits right
    preference = Preference.parse(locality="segment:north-east stairwell-boardroom",
                                  grid_map=office)
    assert preference.locality.start == "north-east stairwell"


@pytest.mark.parametrize(("element", "value", "message"), [
    ("objective", "fastest", r"unknown objective 'fastest'; did you mean 'shortest'\? \(one "
                             r"of: shortest, safest, balanced\)"),
    ("objective", "quick", r"unknown objective 'quick'; expected one of: shortest, safest, "
                           "balanced"),
    ("specificity", "critcal", r"unknown specificity 'critcal'; did you mean 'critical'\?"),
    ("corpus", "landmarks", r"unknown corpus 'landmarks'; did you mean 'landmark'\?"),
    ("locality", "segmnt:1-2", r"unknown locality 'segmnt:1-2'; did you mean 'segment'\?"),
    ("locality", "segment:12", r"a segment is written FROM-TO"),
    ("locality", "position:", r"the locality 'position' needs an argument"),
    ("locality", "global:12", r"the locality 'global' takes no argument"),
])
def test_bad_elements(element, value, message):
    with pytest.raises(PreferenceError, match=message):
        Preference.parse(**{element: value})


def test_cells_are_checked_against_the_map(paper_map):
    with pytest.raises(PreferenceError, match="cell 7 is an obstacle"):
        Preference.parse(locality="position:7", grid_map=paper_map)
    with pytest.raises(PreferenceError, match=r"cell 99 is not on the map \(cells 0 to 24\)"):
        Preference.parse(locality="position:99", grid_map=paper_map)


def test_replace_accepts_strings_and_validates(paper_map):
    preference = Preference.parse(locality="segment:landmark-destination")
    assert preference.replace(locality="global").locality == Locality()
    assert preference.replace(objective=Objective.SAFEST).objective is Objective.SAFEST
    with pytest.raises(PreferenceError, match="unknown preference element 'corpse'; did you "
                                              "mean 'corpus'"):
        preference.replace(corpse="landmark")
    with pytest.raises(PreferenceError, match="unknown place"):
        preference.replace(grid_map=paper_map, locality="position:kitchen")


_LOCALITIES = st.one_of(
    st.just("global"),
    st.builds(lambda a, b: f"segment:{a}-{b}", st.sampled_from(["start", "landmark", "12", "3"]),
              st.sampled_from(["destination", "landmark", "4"])),
    st.builds(lambda cell: f"position:{cell}", st.integers(0, 24)),
    st.builds(lambda name: f"region:{name}", st.sampled_from(["highways", "alleyways"])),
)


@given(objective=st.sampled_from(Objective), locality=_LOCALITIES,
       specificity=st.sampled_from(Specificity), corpus=st.sampled_from(Corpus))
def test_to_dict_round_trips(objective, locality, specificity, corpus):
    preference = Preference.parse(objective, locality, specificity, corpus)
    assert Preference.parse(**preference.to_dict()) == preference
    assert Preference.from_dict(preference.to_dict()) == preference
