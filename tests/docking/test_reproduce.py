import os
import re

from docking.reproduce import CLAIMS, reproduce
from tests.internal.runs import case


def test_report_has_every_claim_with_a_verdict(tmp_path):
    doc = tmp_path / "reproduction.md"
    reproduce(str(tmp_path / "figs"), str(doc), figures=False, runner=case)
    text = doc.read_text()
    rows = [line for line in text.splitlines() if re.match(r"^\| \d+ \|", line)]
    assert len(rows) == len(CLAIMS) == 25
    verdicts = [r.split("|")[8].strip().strip("*") for r in rows]
    assert set(verdicts) <= {"agree", "agree (fitted)", "partial", "disagree"}
    agree = verdicts.count("agree")
    assert f"**{agree} of 25 claims agree without fitting**" in text
    # the review's findings: 5 fitted, 9 and 13 partial; every fitted row says what was chosen
    assert verdicts[4] == "agree (fitted)" and "fitted: " in rows[4]
    assert verdicts[8] == "partial" and verdicts[12] == "partial"
    assert "## Literal and ours" in text and "bias clock" in text
    # every shipped case appears in the case table
    for name in ("s1_unb1_noreset", "s2_unb2_sw2_ff_keep90"):
        assert f"| `{name}` |" in text


def test_reproduce_writes_into_its_folder_and_the_docs_only_when_asked(tmp_path):
    out = tmp_path / "out"
    rep = reproduce(str(out), figures=False, runner=case)
    assert rep.report == str(out / "reproduction.md") and (out / "reproduction.md").is_file()
    assert rep.docs is None and rep.total == 25 and 0 <= rep.agree <= 25
    assert len(rep.disagree) == rep.total - rep.agree
    assert f"**{rep.agree} of 25 claims agree without fitting**" in (out / "reproduction.md").read_text()
    docs = tmp_path / "docs" / "reproduction.md"
    rep2 = reproduce(str(out), str(docs), figures=False, runner=case)
    assert rep2.docs == str(docs) and docs.read_text() == (out / "reproduction.md").read_text()


def test_cli_reproduce_prints_the_tally(tmp_path, capsys, monkeypatch):
    import docking.reproduce as R
    from docking.cli import main

    real = R.reproduce
    monkeypatch.setattr(R, "reproduce", lambda out, docs=None, figures=True: real(out, docs, False, runner=case))
    monkeypatch.chdir(tmp_path)
    code = main(["reproduce", "--out", "o", "--no-figures", "--check"])
    out = capsys.readouterr().out.splitlines()
    tally = out[0].split()
    assert tally[1:5] == ["of", "25", "claims", "agree"] and "fitted" in out[0]
    assert code == (0 if int(tally[0]) == 25 else 1)
    assert out[-1] == "wrote o/reproduction.md" and not (tmp_path / "docs").exists()
    assert main(["reproduce", "--out", "o", "--update-docs", "--docs", "d/r.md"]) == 0
    assert (tmp_path / "d" / "r.md").is_file()
    if os.path.isdir("/proc/self"):
        # refused up front and named: no file can be made in /proc (root's access() says yes)
        capsys.readouterr()
        assert main(["reproduce", "--out", "o", "--update-docs", "--docs", "/proc/r.md"]) == 2
        err = capsys.readouterr().err
        assert "--docs: cannot write /proc/r.md" in err and "--out" not in err
