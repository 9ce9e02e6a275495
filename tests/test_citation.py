"""The citation metadata (CITATION.cff) and the licence."""
from importlib.metadata import version
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parent.parent


def test_citation_file_has_the_required_cff_keys():
    cff = yaml.safe_load((REPO / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0"
    for key in ("message", "title", "authors"):
        assert cff[key], key
    assert cff["type"] == "software" and cff["license"] == "MIT"
    assert str(cff["version"]) == version("shearjam")
    # an entity needs a name, a person at least family-names
    for author in cff["authors"]:
        assert author.get("name") or author.get("family-names"), author
    references = cff["references"]
    assert references
    for reference in references:
        for key in ("type", "title", "authors"):
            assert reference[key], key


def test_licence_is_mit():
    text = (REPO / "LICENSE").read_text()
    assert text.startswith("MIT License") and "the shearjam authors" in text
