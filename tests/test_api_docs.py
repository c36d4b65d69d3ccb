"""docs/api.md lists every public name of hybrid and docking, and each says what it is."""

from pathlib import Path

from docking.apidoc import entries, markdown

ROOT = Path(__file__).resolve().parents[1]


def test_the_api_page_is_current():
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    assert text == markdown(), "docs/api.md is stale: python -m docking.apidoc > docs/api.md"


def test_every_public_name_and_member_says_what_it_is():
    es = entries()
    assert len(es) > 100
    missing = [f"{e['module']}.{e['name']}" for e in es if not e["doc"]]
    missing += [f"{e['module']}.{e['name']}.{n}" for e in es for n, _k, _s, d in e["members"] if not d]
    assert not missing, f"public names without a docstring (or a #: comment): {missing}"
    names = {(e["module"], e["name"]) for e in es}
    for must in [("hybrid", "solve"), ("docking", "run"), ("docking.campaign", "run_tasks"),
                 ("docking.envelope", "envelope"), ("docking.registry", "CONTACT_MODELS")]:
        assert must in names
