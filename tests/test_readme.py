"""The README's commands and snippets, run as written (issue 14, "the first hour").

Every ```sh block runs in bash and every ```python block in this interpreter, in a scratch
directory that looks like the repository's root (symlinks to its top-level entries), in README
order. Two things differ from a user's shell, both ways the README itself offers: the
environment the README calls ``~/.venvs/inchworm`` is the one running these tests
(``INCHWORM_VENV``), and the main job writes to the scratch directory (``INCHWORM_OUT``).
Commands that would take long run shortened by an option the README mentions (``SHORTENED``);
``./run.sh test`` is not run, since it is what runs this file. The build ``./run.sh test``
made is reused (``INCHWORM_SKIP_BUILD=1``, see ``run.sh --help``).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
VENV_AS_WRITTEN = "~/.venvs/inchworm"
# A command as the README writes it -> the command run here, with the option the README
# gives for a shorter run.
SHORTENED = {"./run.sh": "./run.sh --quick"}
# Commands not run here, and why.
NOT_RUN = {"./run.sh test": "it runs this test"}
# A guard against a hang, not a speed target.
HANG_GUARD_S = 1800


def readme_blocks(text: str) -> list[tuple[str, str]]:
    """The fenced ``sh`` and ``python`` blocks of the README, in order: (language, body)."""
    return re.findall(r"^```(sh|python)\n(.*?)^```", text, flags=re.S | re.M)


def commands(block: str) -> list[str]:
    """The commands of a shell block: continuation lines joined, comments and blanks dropped."""
    joined = re.sub(r"\\\n\s*", " ", block)
    out = []
    for line in joined.splitlines():
        words = shlex.split(line, comments=True)
        if words:
            out.append(" ".join(words) if "#" in line else line.strip())
    return out


BLOCKS = readme_blocks(README.read_text(encoding="utf-8"))


def test_the_readme_starts_with_the_two_commands():
    language, body = BLOCKS[0]
    assert language == "sh" and commands(body) == ["./run.sh", "./run.sh test"]


def test_every_shortening_option_is_one_the_readme_mentions():
    text = README.read_text(encoding="utf-8")
    for written, run in SHORTENED.items():
        option = run[len(written) :].strip()
        assert option and option in text, f"{run}: the README does not mention {option!r}"


def test_the_readme_and_docs_point_only_inside_the_repository():
    texts = {README: README.read_text(encoding="utf-8")}
    texts.update({p: p.read_text(encoding="utf-8") for p in sorted((ROOT / "docs").glob("*.md"))})
    for path, text in texts.items():
        for outside in ("../shared", "MODEL.md", "FORMAT.md"):
            assert outside not in text, f"{path.name} points at {outside}"
        for link in re.findall(r"\]\(([^)#]+)\)", text):
            if "://" not in link:
                assert (path.parent / link).exists(), f"{path.name} links to {link}, which does not exist"


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    """A directory that looks like the repository's root, for outputs the README writes there."""
    where = tmp_path_factory.mktemp("readme")
    for entry in ROOT.iterdir():
        if entry.name not in {".git", "out", "target"}:
            (where / entry.name).symlink_to(entry)
    return where


def environment(scratch: Path) -> dict[str, str]:
    env = dict(os.environ)
    venv_bin = str(Path(sys.executable).parent)
    # A user's shell has neither this venv nor the CLI on PATH until `source …/activate`.
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep) if p != venv_bin)
    env.pop("VIRTUAL_ENV", None)
    env.update(
        INCHWORM_VENV=sys.prefix,
        INCHWORM_OUT=str(scratch / "out"),
        INCHWORM_SKIP_BUILD="1",
        MPLBACKEND="Agg",
        PYTHONUNBUFFERED="1",
    )
    return env


def as_run_here(command: str) -> str:
    command = SHORTENED.get(command, command)
    return command.replace(VENV_AS_WRITTEN, shlex.quote(sys.prefix))


def run(argv: list[str], scratch: Path, what: str) -> str:
    """Runs ``argv`` in ``scratch``; fails on a non-zero exit or a traceback. Returns stderr."""
    done = subprocess.run(
        argv, cwd=scratch, env=environment(scratch), capture_output=True, text=True, timeout=HANG_GUARD_S
    )
    assert done.returncode == 0, f"{what} failed ({done.returncode}):\n{done.stdout[-4000:]}\n{done.stderr[-4000:]}"
    assert "Traceback" not in done.stderr, done.stderr[-4000:]
    return done.stderr


@pytest.mark.parametrize("index", range(len(BLOCKS)), ids=[f"{lang}-{i}" for i, (lang, _) in enumerate(BLOCKS)])
def test_readme_block_runs_as_written(index: int, scratch: Path):
    language, body = BLOCKS[index]
    if language == "python":
        run([sys.executable, "-c", body], scratch, f"README python block {index}")
        return
    # The `source` lines of earlier blocks: a README reader's shell keeps them.
    setup = [c for lang, b in BLOCKS[:index] if lang == "sh" for c in commands(b) if c.startswith("source ")]
    todo = [c for c in commands(body) if c not in NOT_RUN]
    if not todo:
        pytest.skip(f"nothing to run here: {', '.join(f'{c} ({NOT_RUN[c]})' for c in commands(body))}")
    lines = ["set -euo pipefail"] + [as_run_here(c) for c in setup]
    for command in todo:
        lines += [f"echo {shlex.quote('+ ' + command)} >&2", as_run_here(command)]
    stderr = run(["bash", "-c", "\n".join(lines)], scratch, f"README sh block {index}")
    # The demos command what the robot may be commanded (the CLI warns otherwise).
    assert "outside the robot's command limits" not in stderr, stderr[-4000:]
