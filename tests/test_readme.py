"""The README and the documents as a contract: the README's usage block runs top to bottom on a
fresh copy of the cases with the installed `sphwave` command, the README stays short, relative
links resolve, and no file carries working-log words, commit hashes or paths of one machine."""
from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

# appended to every `sphwave run` of the usage block: 200 particles instead of 5 000 (the
# periods stay, so that `--at 1,3` finds its snapshots); a few seconds a run
SMALL_RUN = ["--set", "discretization.H_dx=10"]
# sweeps run as written only when they are this small; any other becomes a dry run
TINY_SWEEP = "cases/sweep_tiny.yaml"
# what the usage block's comments say lands where
PROMISED_FILES = ["runs/wc2/run.h5", "runs/wc2/run.xdmf", "runs/wc2/energy_decay.png",
                  "runs/wc2/vtu/run.pvd", "runs/kernels/kernels.png",
                  "runs/sweep_tiny/report/report.md", "runs/sweep_tiny/report/report.html"]

WORKING_LOG_WORD = "sit" + "ting"          # spelled apart so that this file does not hold it
MAX_README_LINES = 300


def section(text: str, heading: str) -> str:
    """The text under a '## heading' up to the next heading of that level."""
    m = re.search(rf"^## {re.escape(heading)}\n(.*?)(?=^## |\Z)", text, re.S | re.M)
    assert m, f"README has no '## {heading}' section"
    return m.group(1)


def usage_commands() -> list[list[str]]:
    """Every command line of the first ```bash block of the README's Usage section, split."""
    m = re.search(r"```bash\n(.*?)```", section(README.read_text(), "Usage"), re.S)
    assert m, "README's Usage section has no ```bash block"
    return [argv for line in m.group(1).splitlines() if (argv := shlex.split(line, comments=True))]


def small(argv: list[str]) -> list[str]:
    """The command as the test runs it: small runs, long sweeps listed only."""
    if argv[1] == "run":
        return argv + SMALL_RUN
    if argv[1] == "sweep" and "--dry-run" not in argv and TINY_SWEEP not in argv:
        return argv + ["--dry-run"]
    return argv


def test_small_keeps_the_command_and_shrinks_only_runs_and_long_sweeps():
    run = ["sphwave", "run", "cases/standing_wave.yaml", "--out", "runs/x"]
    assert small(run) == run + SMALL_RUN
    assert small(["sphwave", "sweep", "cases/paper.yaml", "--jobs", "2"])[-1] == "--dry-run"
    assert small(["sphwave", "sweep", TINY_SWEEP, "--jobs", "2"]) == ["sphwave", "sweep", TINY_SWEEP,
                                                                     "--jobs", "2"]
    assert small(["sphwave", "report", "runs/x"]) == ["sphwave", "report", "runs/x"]


def test_the_usage_block_runs_top_to_bottom_on_a_fresh_copy_of_the_cases(tmp_path):
    sphwave = Path(sys.executable).parent / "sphwave"
    assert sphwave.exists(), f"no installed sphwave beside {sys.executable} (make install)"
    commands = usage_commands()
    assert len(commands) >= 10, "the usage block lost its commands"
    shutil.copytree(ROOT / "cases", tmp_path / "cases")
    for argv in commands:
        assert argv[0] == "sphwave", f"the usage block runs sphwave only, not {argv[0]!r}"
        if argv[1] == "run":
            assert "--out" in argv, f"every run names its --out: {shlex.join(argv)}"
        cmd = small(argv)
        p = subprocess.run([str(sphwave), *cmd[1:]], cwd=tmp_path, capture_output=True, text=True,
                           timeout=300)
        assert p.returncode == 0, (f"README usage: `{shlex.join(cmd)}` exited {p.returncode}:\n"
                                   f"{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    missing = [f for f in PROMISED_FILES if not (tmp_path / f).is_file()]
    assert not missing, f"the usage block did not write {missing}"


def test_the_readme_is_at_most_300_lines():
    n = len(README.read_text().splitlines())
    assert n <= MAX_README_LINES, f"README.md has {n} lines (at most {MAX_README_LINES})"


def exit_codes(text: str) -> list[tuple[str, str]]:
    """(code, the first word of four or more letters of its meaning) after "Exit codes:"."""
    listed = " ".join(text.split()).split("Exit codes:")[1].split(". ")[0]
    return [(code, re.search(r"[A-Za-z]{4,}", meaning).group(0)) for code, meaning in
            re.findall(r"(?:^|[;:,] )(\d+) ([^;,]+)", listed.strip())]


def test_the_readme_lists_the_exit_codes_that_the_help_lists():
    """Both give 0, 1, 2, 3 and 130, each with the same meaning."""
    from typer.testing import CliRunner

    from sphcli.cli import app

    in_help = exit_codes(CliRunner().invoke(app, ["--help"], terminal_width=200).output)
    assert [c for c, _ in in_help] == ["0", "1", "2", "3", "130"], in_help
    assert exit_codes(README.read_text()) == in_help


def tracked_files() -> list[Path]:
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    return [ROOT / name for name in out.decode().split("\0") if name and (ROOT / name).is_file()]


def test_no_tracked_file_holds_the_working_log_word():
    hits = [str(p.relative_to(ROOT)) for p in tracked_files()
            if WORKING_LOG_WORD.encode() in p.read_bytes().lower()]
    assert not hits, f"'{WORKING_LOG_WORD}' in {hits}"


def prose_documents() -> list[Path]:
    return [README, ROOT / "CHANGELOG.md", *sorted((ROOT / "docs").rglob("*.md"))]


# a word of 7-40 hex digits with a digit and a letter in it, not part of a path, name or number
HEX_WORD = re.compile(r"(?<![\w./#-])(?=[0-9a-f]*\d)(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}(?![\w./-])")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def commit_like_words(text: str) -> list[str]:
    """Commit-hash-like words of a Markdown text's prose: link targets and HTML tags left out."""
    prose = LINK.sub("", re.sub(r"</?[A-Za-z][^<>]*>", "", text))
    return HEX_WORD.findall(prose)


def test_commit_like_words_are_found_in_prose_but_not_in_names_colours_or_numbers():
    assert commit_like_words("measured against 874f8b5 and (1ee9a01)") == ["874f8b5", "1ee9a01"]
    assert commit_like_words("pairs with r < 2h, against 810c16c, p > 0") == ["810c16c"]
    assert commit_like_words("![f](figures/a1b2c3d4e5.png) <td bgcolor='#aabbcc1'> 1.0e6 "
                             "deadbeefcafe 2026-12-15 3.04e+06") == []


def test_no_commit_hash_in_the_readme_or_the_documents():
    hits = {str(p.relative_to(ROOT)): words for p in prose_documents()
            if (words := commit_like_words(p.read_text()))}
    assert not hits, f"commit-like words in prose: {hits}"


# a path of one machine: /work/, /home/, /tmp/, ... at the start of a path
MACHINE_PATH = re.compile(r"(?<![\w.~-])/(?:work|home|tmp|root|Users|mnt|scratch)/")


def test_no_absolute_path_in_the_committed_results():
    hits = []
    for p in sorted((ROOT / "docs" / "results").rglob("*")):
        if p.suffix in (".md", ".html"):
            text = re.sub(r"data:[^\"')\s]+", "", p.read_text())    # embedded figures
            hits += [f"{p.relative_to(ROOT)}: {m.group(0)}" for m in MACHINE_PATH.finditer(text)]
    assert not hits, f"absolute paths in docs/results: {hits}"


def test_machine_paths_are_recognised():
    assert MACHINE_PATH.search("sweep file `/work/main/cases/paper_small.yaml`")
    assert not MACHINE_PATH.search("sweep file `cases/paper_small.yaml`, runs/tmp/x")


def test_every_relative_link_of_the_readme_and_the_documents_resolves():
    broken = []
    for doc in prose_documents():
        for target in LINK.findall(doc.read_text()):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue
            if not (doc.parent / target.split("#")[0]).exists():
                broken.append(f"{doc.relative_to(ROOT)} -> {target}")
    assert not broken, f"broken links: {broken}"
