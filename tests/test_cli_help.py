"""Help pages and the parser's own errors (sphcli/cli/parsing.py): every mistake is one line
`error: ...` with exit status 2, `-h` is `--help`, flags show no value type, help text keeps
its brackets, every page has examples whose options exist, and `--threads` is checked."""
import os
import shlex

import pytest
from typer.main import get_command
from typer.testing import CliRunner

from sphcli.cli import app
from sphcli.cli.parsing import EXAMPLES

runner = CliRunner()
PAGES = ["", "run", "info", "analyze", "analyze energy", "analyze vorticity", "analyze rdf",
         "analyze dissipation", "kernels", "export", "sweep", "report"]


def one_error_line(res) -> str:
    assert res.exit_code == 2, res.output
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("error: ") and "╭" not in res.stderr and res.stdout == ""
    return lines[0]


@pytest.mark.parametrize("args, needle", [
    (["run", "cases/smoke.yaml", "--nope"], "No such option: --nope"),
    (["run"], "Missing argument"),
    (["run", "cases/smoke.yaml", "--threads", "two"], "'--threads'"),
    (["analyze", "energy", "--log"], "Missing argument"),
    (["sweep", "cases/sweep_tiny.yaml", "--jobs"], "--jobs"),
    (["nosuchcommand"], "No such command"),
])
def test_the_parsers_errors_are_one_error_line_with_exit_2(args, needle):
    line = one_error_line(runner.invoke(app, args))
    assert needle in line and "--help" in line


def test_dash_h_is_help_on_every_page():
    for page in PAGES:
        args = page.split()
        short, long_ = runner.invoke(app, args + ["-h"]), runner.invoke(app, args + ["--help"])
        assert short.exit_code == 0 and short.stdout == long_.stdout, page
        assert "Usage: " in short.stdout and "Options" in short.stdout


def test_no_page_shows_bool_for_a_flag_and_every_page_has_examples():
    for page in PAGES:
        res = runner.invoke(app, page.split() + ["--help"], env={"COLUMNS": "200"})
        assert res.exit_code == 0, page
        assert "<bool>" not in res.stdout, page
        assert "Examples:" in res.stdout and "sphwave " in res.stdout.split("Examples:")[1], page


def test_help_text_keeps_its_square_brackets():
    res = runner.invoke(app, ["sweep", "--help"], env={"COLUMNS": "200"})
    assert "pip install 'sphwave[hpc]'" in res.stdout


COMMAND_WORDS = {"run", "info", "analyze", "energy", "vorticity", "rdf", "dissipation", "pairs",
                 "kernels", "export", "sweep", "report"}


def _command(path: str):
    cmd = get_command(app)
    for part in path.split():
        cmd = cmd.commands[part]
    return cmd


@pytest.mark.parametrize("page", sorted(EXAMPLES))
def test_every_example_names_a_real_command_and_real_options(page):
    for example in EXAMPLES[page]:
        words = shlex.split(example.split("   (")[0].split("&&")[0])
        assert words[0] == "sphwave"
        path = " ".join(w for w in words[1:3] if w in COMMAND_WORDS)
        cmd = _command(path)
        assert path.startswith(page.split(" ")[0]) or page == "", (page, example)
        known = {o for p in cmd.params for o in p.opts + p.secondary_opts} | {"-h", "--help"}
        for w in words:
            if w.startswith("-"):
                assert w in known, (example, w)


def test_a_flag_given_a_value_is_refused_as_an_extra_argument():
    line = one_error_line(runner.invoke(app, ["run", "-q", "true", "cases/smoke.yaml"]))
    assert "unexpected extra argument" in line


@pytest.mark.parametrize("command", [["run", "cases/smoke.yaml"],
                                     ["sweep", "cases/sweep_tiny.yaml", "--dry-run"]])
@pytest.mark.parametrize("value", ["-1", "999"])
def test_threads_out_of_range_is_refused_naming_the_limit(tmp_path, command, value):
    res = runner.invoke(app, command + ["--threads", value, "--out", str(tmp_path / "x")])
    line = one_error_line(res)
    limit = os.cpu_count()
    assert line.startswith(f"error: --threads {value}: ") and f"{limit}" in line
    assert "cores of this machine" in line and not (tmp_path / "x").exists()


def test_threads_on_a_cluster_is_capped_at_a_sane_number_not_the_local_cores():
    res = runner.invoke(app, ["sweep", "cases/sweep_tiny.yaml", "--dry-run", "--cluster", "slurm",
                              "--threads", "5000"])
    assert "at most 1024" in one_error_line(res)


BOX = "│╭╰"


def _help_page(page: str, columns: int) -> str:
    res = runner.invoke(app, page.split() + ["--help"], env={"COLUMNS": str(columns)})
    assert res.exit_code == 0, (page, res.output)
    return res.stdout


def _prose_and_examples(text: str):
    """The lines of a help page outside its boxes, split into prose paragraphs and the example
    lines (those after `Examples:` up to the next blank line)."""
    paragraphs, examples, current, in_examples = [], [], [], False
    for raw in text.splitlines():
        line = raw.rstrip()
        if line.lstrip()[:1] in tuple(BOX):
            line = ""
        if not line.strip():
            if current and not in_examples:
                paragraphs.append(current)
            current, in_examples = [], False
            continue
        if line.strip() == "Examples:":
            in_examples = True
            continue
        (examples if in_examples else current).append(line)
    if current and not in_examples:
        paragraphs.append(current)
    return paragraphs, examples


@pytest.mark.parametrize("columns", [80, 100])
@pytest.mark.parametrize("page", PAGES)
def test_help_prose_reflows_to_the_terminal_and_examples_are_never_broken(page, columns):
    """typer keeps a docstring's line breaks: at 80 columns a sentence broke after a few words
    ("... one progress line" / "every output..."). Every paragraph now fills the width: no line
    of it ends short of the margin when the next one goes on with the sentence (starts with a
    lowercase letter); every example is one line `  sphwave ...`, indented as on every page."""
    text = _help_page(page, columns)
    assert "<bool>" not in text
    assert all(len(line.rstrip()) <= columns for line in text.splitlines())
    paragraphs, examples = _prose_and_examples(text)
    assert paragraphs and examples, page
    for paragraph in paragraphs:
        for line, following in zip(paragraph, paragraph[1:]):
            word = following.split()[0]
            broken = len(line) < columns - 20 and word[:1].islower()
            assert not broken, f"{page!r} at {columns}: {line!r} / {following!r}"
    for line in examples:
        assert line.startswith("   sphwave "), (page, columns, line)   # margin 1 + indent 2


def _commands(cmd, path=""):
    yield path, cmd
    for name, sub in getattr(cmd, "commands", {}).items():
        yield from _commands(sub, f"{path} {name}".strip())


def test_help_texts_are_one_line_a_paragraph_so_lists_of_commands_reflow_too():
    """The commands' one-line summaries in `sphwave --help` come from the same text: a paragraph
    holds no line break (only blank lines part paragraphs), in a command's help and an option's."""
    for path, cmd in _commands(get_command(app)):
        texts = [cmd.help or "", cmd.short_help or ""]
        texts += [getattr(p, "help", None) or "" for p in cmd.params]
        for text in texts:
            for paragraph in text.split("\n\n"):
                assert "\n" not in paragraph, (path, paragraph)


def test_every_example_fits_an_80_column_page():
    from sphcli.cli.parsing import EXAMPLE_WIDTH

    for page, examples in EXAMPLES.items():
        for example in examples:
            assert len(example) <= EXAMPLE_WIDTH, (page, example)


def test_reflow_joins_a_paragraphs_lines_and_keeps_a_marked_block():
    from sphcli.cli.parsing import reflow

    assert reflow("One line.\n\n  A wrapped\n  paragraph.\n") == "One line.\n\nA wrapped paragraph."
    assert reflow("Head.\n\n\b\nkeep\nthese") == "Head.\n\nkeep\nthese"
