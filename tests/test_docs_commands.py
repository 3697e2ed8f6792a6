"""The commands shown in README.md and docs/*.md exist and parse.

Every ``vhip-roa ...`` command in a fenced ``bash`` block is parsed by the CLI's own
argparse parser (nothing runs), and every flag of an inline ``vhip-roa SUBCOMMAND ...``
synopsis must be an option of that subcommand. The README's two set-up commands are checked
verbatim (``.ci/run`` runs the test one), and every docs page must be linked from it.
"""

import argparse
import contextlib
import io
import re
import shlex
from pathlib import Path

import pytest

from vhip_jax.cli import build_parser

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOC_FILES = [README, *sorted((ROOT / "docs").glob("*.md"))]

SETUP_COMMANDS = (
    "pip install -e . && vhip-roa paper",
    'pip install -e ".[test]" && ruff check . && ruff format --check . && lint-imports && pytest',
)
FENCE = re.compile(r"^[ \t]*```(\w*)[^\n]*\n(.*?)^[ \t]*```", re.M | re.S)
INLINE = re.compile(r"`(vhip-roa [^`]+)`")
SEPARATORS = {"&&", "||", ";", "|", "&", "(", ")", ";;"}
REDIRECTS = {">", ">>", "<", "2>", "&>"}
SHELL_WORDS = {"do", "then", "else", "time", "!", "{", "}"}
ASSIGNMENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*=")
FLAG = re.compile(r"^\[*(--?[A-Za-z][\w-]*)")


def bash_blocks(text: str):
    """``(line number, block text)`` of each fenced bash block."""
    for match in FENCE.finditer(text):
        if match.group(1) in ("bash", "sh", "shell"):
            yield text.count("\n", 0, match.start(2)) + 1, match.group(2)


def shell_commands(block: str):
    """``(line offset, argv)`` of every simple command of a bash block, ``$(...)`` replaced
    by one word, environment assignments and shell keywords dropped."""
    lines = block.replace("\\\n", " ").split("\n")
    for offset, line in enumerate(lines):
        line = re.sub(r"\$\([^()]*\)", "SUBSTITUTED", line)
        lexer = shlex.shlex(line, posix=True, punctuation_chars=True)
        lexer.whitespace_split = True
        command = []
        tokens = list(lexer) + [";"]
        skip = False
        for token in tokens:
            if skip:
                skip = False
            elif token in REDIRECTS:
                skip = True
            elif token in SEPARATORS:
                if command:
                    yield offset, command
                command = []
            elif not command and (ASSIGNMENT.match(token) or token in SHELL_WORDS):
                continue
            else:
                command.append(token)


def vhip_arguments(argv):
    """The arguments after ``vhip-roa`` (or ``python -m vhip_jax``), or None."""
    if argv[:1] == ["vhip-roa"]:
        return argv[1:]
    if argv[:1] in (["python"], ["python3"]) and argv[1:3] == ["-m", "vhip_jax"]:
        return argv[3:]
    return None


def documented_commands(path: Path, text: str | None = None):
    """``("file:line", arguments)`` of every vhip-roa command in the bash blocks."""
    text = path.read_text() if text is None else text
    for line, block in bash_blocks(text):
        for offset, argv in shell_commands(block):
            arguments = vhip_arguments(argv)
            if arguments is not None:
                yield f"{path.name}:{line + offset}", arguments


def parse_error(arguments) -> str | None:
    """None when the CLI's parser accepts ``arguments``, else argparse's message."""
    stderr = io.StringIO()
    try:
        with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
            build_parser().parse_args(arguments)
    except SystemExit as error:
        if error.code == 0 and ("-h" in arguments or "--help" in arguments):
            return None
        return stderr.getvalue().strip() or f"exit {error.code}"
    return None


def subcommands() -> dict:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def synopsis_error(synopsis: str, parsers: dict) -> str | None:
    """None when an inline ``vhip-roa SUBCOMMAND ...`` names a subcommand and only its
    flags, else what is wrong."""
    words = synopsis.split()
    if len(words) == 2 and words[1].startswith("-"):  # an option of vhip-roa itself
        top = build_parser()._option_string_actions
        return None if words[1] in top else f"vhip-roa has no option {words[1]!r}"
    if len(words) < 2 or words[1] not in parsers:
        return f"unknown subcommand in {synopsis!r}"
    known = parsers[words[1]]._option_string_actions
    for word in words[2:]:
        match = FLAG.match(word)
        if match and match.group(1).split("=")[0] not in known:
            return f"{words[1]} has no option {match.group(1)} ({synopsis!r})"
    return None


def inline_synopses(path: Path, text: str | None = None):
    text = path.read_text() if text is None else text
    for block in FENCE.finditer(text):  # fenced blocks are parsed in full instead
        text = text.replace(block.group(0), "")
    return INLINE.findall(text)


COMMANDS = [item for path in DOC_FILES for item in documented_commands(path)]


@pytest.mark.parametrize("where, arguments", COMMANDS, ids=[where for where, _ in COMMANDS] or None)
def test_documented_command_parses(where, arguments):
    error = parse_error(arguments)
    assert error is None, f"{where}: vhip-roa {shlex.join(arguments)}: {error}"


def test_inline_synopses_name_real_subcommands_and_flags():
    parsers = subcommands()
    errors = [
        f"{path.name}: {error}"
        for path in DOC_FILES
        for synopsis in inline_synopses(path)
        if (error := synopsis_error(synopsis, parsers))
    ]
    assert not errors, "\n".join(errors)


def test_readme_keeps_its_setup_commands():
    blocks = "\n".join(block for _, block in bash_blocks(README.read_text()))
    lines = {line.strip() for line in blocks.splitlines()}
    for command in SETUP_COMMANDS:
        assert command in lines, f"README.md lost its set-up command {command!r}"
    assert {"paper", "sweep", "info"} <= {arguments[0] for _, arguments in COMMANDS}


def test_readme_links_every_docs_page():
    readme = README.read_text()
    for page in DOC_FILES[1:]:
        assert f"(docs/{page.name})" in readme, f"README.md does not link docs/{page.name}"


@pytest.mark.parametrize("path", DOC_FILES, ids=[p.name for p in DOC_FILES])
def test_relative_links_resolve(path):
    links = re.findall(r"\]\(([^)\s]+)\)", path.read_text())
    missing = [
        link
        for link in links
        if "://" not in link
        and not link.startswith("#")
        and not (path.parent / link.split("#")[0]).exists()
    ]
    assert not missing, f"{path.name}: broken links {missing}"


def test_the_check_fails_on_unknown_flags_and_subcommands():
    text = (
        "```bash\n"
        "vhip-roa info results/fig6.h5\n"
        "X=1 vhip-roa sweep c.toml -o out.h5 --no-such-flag && echo done\n"
        "for f in a b; do vhip-roa no-such-command $f; done\n"
        "```\n"
        "Inline: `vhip-roa sweep CONFIG -o OUT.h5 [--frobnicate]`, `vhip-roa nope`,\n"
        "`vhip-roa --version`, `vhip-roa --versions`.\n"
    )
    found = list(documented_commands(Path("sample.md"), text))
    assert [arguments[0] for _, arguments in found] == ["info", "sweep", "no-such-command"]
    errors = [parse_error(arguments) for _, arguments in found]
    assert errors[0] is None
    assert "--no-such-flag" in errors[1]
    assert "no-such-command" in errors[2]
    parsers = subcommands()
    synopses = inline_synopses(Path("sample.md"), text)
    assert "--frobnicate" in synopsis_error(synopses[0], parsers)
    assert "unknown subcommand" in synopsis_error(synopses[1], parsers)
    assert synopsis_error(synopses[2], parsers) is None
    assert "no option '--versions'" in synopsis_error(synopses[3], parsers)
