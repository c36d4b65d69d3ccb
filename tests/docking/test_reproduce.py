import re

from docking.reproduce import CLAIMS, reproduce
from tests.internal.runs import case


def test_report_has_every_claim_with_a_verdict(tmp_path):
    doc = tmp_path / "reproduction.md"
    reproduce(str(tmp_path / "figs"), str(doc), figures=False, runner=case)
    text = doc.read_text()
    rows = [line for line in text.splitlines() if re.match(r"^\| \d+ \|", line)]
    assert len(rows) == len(CLAIMS) == 25
    verdicts = [r.split("|")[6].strip() for r in rows]
    assert set(verdicts) <= {"yes", "**no**"}
    agree = verdicts.count("yes")
    assert f"**{agree} of 25 claims agree.**" in text
    # every shipped case appears in the case table
    for name in ("s1_unb1_noreset", "s2_unb2_sw2_ff_keep90"):
        assert f"| `{name}` |" in text
