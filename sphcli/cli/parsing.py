"""How sphwave reads its command line and explains itself (typer on its bundled click).

* A mistake the parser finds (an unknown option, a missing argument, `--threads two`) ends like
  every other mistake of the command line: one line `error: ...` on stderr and exit status 2,
  not a boxed panel.
* `-h` is `--help`.
* A flag's help shows no value type: flags take no value (`--quiet`, never `--quiet true`).
* Help text is printed as written: `pip install 'sphwave[hpc]'` keeps its `[hpc]` (rich would
  read it as markup and drop it).
* Help prose reflows to the terminal's width: a docstring's paragraphs (blank-line separated)
  are joined into one line each, so a page at 80 or 100 columns never breaks a sentence where
  the source happened to wrap it. A paragraph that starts with `\\b` keeps its line breaks.
* Every help page ends with examples (`EXAMPLES`, by command path), one a line, indented alike
  on every page; each fits an 80-column terminal, so none is broken when copied.

`style_commands(app)` applies this to every command of the app; `SphwaveGroup` is the class of
the app and of its sub-groups.
"""
from __future__ import annotations

import inspect
import sys

import typer
from rich.markup import escape
from typer.core import TyperCommand, TyperGroup

# typer bundles its own click; its exceptions are not re-exported by typer itself
from typer._click.exceptions import ClickException, NoArgsIsHelpError, UsageError

CONTEXT_SETTINGS = {"help_option_names": ["-h", "--help"]}

EXAMPLE_WIDTH = 76   # 80 columns less the page's margins (1 + 1) and the examples' indent (2)

EXAMPLES = {   # each at most EXAMPLE_WIDTH characters: the page fits 80 columns
    "": ["sphwave run cases/smoke.yaml --out runs/smoke",
         "sphwave analyze energy runs/smoke",
         "sphwave sweep cases/sweep_tiny.yaml --jobs 2",
         "sphwave report runs/sweep_tiny",
         "sphwave run -h   (help of one command)"],
    "run": ["sphwave run cases/smoke.yaml --out runs/smoke",
            "sphwave run cases/smoke.yaml --set physics.Re=inf --set time.periods=1",
            "sphwave run cases/smoke.yaml --out runs/smoke --resume",
            "sphwave run cases/smoke.yaml --out runs/smoke --resume --set time.periods=1"],
    "info": ["sphwave info runs/smoke",
             "sphwave info runs/smoke --json"],
    "analyze": ["sphwave analyze energy runs/smoke",
                "sphwave analyze vorticity runs/smoke --at 0.1,0.3"],
    "analyze energy": ["sphwave analyze energy runs/smoke",
                       "sphwave analyze energy runs/a runs/b --log --out figures",
                       "sphwave analyze energy runs/smoke --json --no-plot"],
    "analyze vorticity": ["sphwave analyze vorticity runs/smoke",
                          "sphwave analyze vorticity runs/smoke --at 0.1 --at 0.3 --vmax 0.1"],
    "analyze dissipation": ["sphwave analyze dissipation runs/smoke --at 0.2",
                            "sphwave analyze dissipation runs/a runs/b --at 1 --window 0.5"],
    "analyze pairs": ["sphwave analyze pairs runs/smoke",
                      "sphwave analyze pairs runs/smoke --at 0.1,0.3 --within 0.6 --json"],
    "analyze rdf": ["sphwave analyze rdf runs/smoke",
                    "sphwave analyze rdf runs/smoke --at all --all --no-plot"],
    "kernels": ["sphwave kernels",
                "sphwave kernels --plot --out figures --format pdf"],
    "export": ["sphwave export runs/smoke   (runs/smoke/vtu/run.pvd opens in ParaView)",
               "sphwave export runs/smoke --at 0.1,0.3 --out vtu"],
    "sweep": ["sphwave sweep cases/sweep_tiny.yaml --dry-run",
              "sphwave sweep cases/sweep_tiny.yaml --jobs 2 --threads 1",
              "sphwave sweep cases/paper.yaml --cluster slurm --cluster-opt queue=short"],
    "report": ["sphwave report runs/sweep_tiny",
               "sphwave report runs/sweep_tiny --wide --no-figures",
               "sphwave report runs/sweep_tiny --out docs/results --fit em_ripple"],
}


def examples_epilog(path: str) -> str | None:
    """The examples of the command `path` ('' the app, 'analyze energy'), one a line."""
    lines = EXAMPLES.get(path)
    if not lines:
        return None
    return "\n".join(["Examples:"] + [f"  {line}" for line in lines])


def reflow(text: str) -> str:
    """`text` (a docstring) with every paragraph on one line: the lines of a paragraph joined by
    one space, paragraphs still apart by a blank line. A paragraph starting with `\\b` (click's
    mark for "keep these lines") keeps its line breaks, the mark removed."""
    paragraphs = []
    for paragraph in inspect.cleandoc(text).split("\n\n"):
        if paragraph.startswith("\b"):
            paragraphs.append(paragraph[1:].lstrip("\n"))
        else:
            paragraphs.append(" ".join(line.strip() for line in paragraph.splitlines()
                                       if line.strip()))
    return "\n\n".join(p for p in paragraphs if p)


def _epilog(text: str) -> str:
    """The epilog as typer should print it. typer dedents the epilog by the indentation common to
    its lines after the first (inspect.cleandoc), which strips the examples' indentation on a
    page whose epilog is the examples alone but not on one with a paragraph after them; a first
    empty line makes the heading `Examples:` (not indented) count, so every page keeps it."""
    return "\n" + text.lstrip("\n")


def _flag_without_type(option):
    """A flag (or the help option) shown without a value type: typer would show <bool>."""
    if option is not None and option.metavar is None:
        option.metavar = ""
    return option


def _plain_help(command) -> None:
    """Help printed as written (reflowed to the terminal), and no value type shown for flags."""
    if command.help:
        command.help = escape(reflow(command.help))
    if command.short_help:
        command.short_help = escape(reflow(command.short_help))
    if command.epilog:
        command.epilog = _epilog(escape(command.epilog))
    for param in command.params:
        if getattr(param, "help", None):
            param.help = escape(reflow(param.help))
        if getattr(param, "is_flag", False):
            _flag_without_type(param)


class SphwaveCommand(TyperCommand):
    """A command with the help conventions of this module."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        _plain_help(self)

    def get_help_option(self, ctx):
        return _flag_without_type(super().get_help_option(ctx))


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def usage_error_line(exc: UsageError) -> str:
    """`error: <the parser's message> (see 'sphwave run --help')` as one line."""
    message = _one_line(exc.format_message())
    ctx = exc.ctx
    where = ctx.command_path if ctx is not None else "sphwave"
    return f"error: {message} (see '{where} --help')"


class SphwaveGroup(TyperGroup):
    """The app and its sub-groups: the help conventions of this module, and the parser's own
    errors as one line `error: ...` with exit status 2."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        _plain_help(self)

    def get_help_option(self, ctx):
        return _flag_without_type(super().get_help_option(ctx))

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        try:
            code = super().main(args=args, prog_name=prog_name, complete_var=complete_var,
                                standalone_mode=False, **extra)
        except NoArgsIsHelpError as exc:     # `sphwave` or `sphwave analyze` alone: the help
            typer.echo(exc.ctx.get_help())
            code = 0
        except UsageError as exc:
            typer.echo(usage_error_line(exc), err=True)
            code = 2
        except ClickException as exc:
            typer.echo(f"error: {_one_line(exc.format_message())}", err=True)
            code = exc.exit_code
        except typer.Abort:
            typer.echo("error: aborted", err=True)
            code = 1
        code = code if isinstance(code, int) else 0
        if standalone_mode:
            sys.exit(code)
        return code


def style_commands(app: typer.Typer, path: str = "") -> None:
    """Give every command of `app` (sub-groups included) the class and examples of this module."""
    for info in app.registered_commands:
        name = info.name or (info.callback.__name__ if info.callback else "")
        if info.cls is None or info.cls is TyperCommand:
            info.cls = SphwaveCommand
        if info.context_settings is None:
            info.context_settings = dict(CONTEXT_SETTINGS)
        examples = examples_epilog(f"{path} {name}".strip())
        info.epilog = "\n\n".join(e for e in (examples, info.epilog) if e) or None
    for group in app.registered_groups:
        sub = group.typer_instance
        if sub is not None:
            style_commands(sub, f"{path} {group.name or sub.info.name}".strip())
