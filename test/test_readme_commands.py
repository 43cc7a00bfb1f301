"""Every command in a README's shell code block (the root README, the package READMEs and docs/*.md,
fences marked bash/sh/shell) is run here as written, unless the README marks it. A mark is a shell
comment that begins with a kind and a colon, then the reason: `# long run: ...`, `# ROS host: ...`,
`# network: ...` or `# root: ...` (MARKS). At the end of a command's line it marks that command; on a
line of its own it marks every command below it, up to a blank line or the block's end (a mark at the
end of a line wins). A marked command is checked instead: the program exists, its arguments parse (the
command's own argparse parser, stopped before the work), the files it names are there, a launch file
declares the arguments given, a ros2 executable is installed, a message type and its fields exist, a
bag recorder's topic filter takes the run's topics. A command that no longer exists, an argument it no
longer takes, a file that is gone, an unmarked command that fails as written, or a mark without a
reason fails. The test prints how many commands it ran and how many it checked (per kind of mark);
none is skipped."""
import argparse
import contextlib
import functools
import importlib.metadata
import importlib.util
import io
import os
import re
import runpy
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from helpers import PYTHON, REPO

REPO = Path(REPO)
BIN = Path(PYTHON).parent
DOCS = ["README.md", *sorted(str(p.relative_to(REPO)) for p in REPO.glob("src/*/README*.md")),
        *sorted(str(p.relative_to(REPO)) for p in REPO.glob("docs/*.md"))]
SHELL_FENCE = re.compile(r"^```(bash|sh|shell)\s*\n(.*?)^```", re.S | re.M)
OUTPUT_FLAGS = {"--png", "--record", "--out", "--bag", "--metrics-json", "-o", "--html", "--log-dir", "--json-out"}
REPO_DIRS = ("config/", "scripts/", "benchmarks/", "examples/", "test/", "src/", "docs/")

# What a README's mark says of a command, the reason it is checked rather than run here.
MARKS = {
    "long run": "minutes or more, or until Ctrl-C: a ROS graph until formation, training, evaluation, a server",
    "ROS host": "a ROS 2 host: a node or launch that runs until Ctrl-C, or the ROS 2 CLI on a running graph",
    "network": "reaches beyond this machine (the package index)",
    "root": "needs root (network namespaces)",
}
MARK = re.compile(rf"({'|'.join(MARKS)})\b(:?)\s*(.*)")
MIN_REASON_WORDS = 2


@dataclass
class Command:
    doc: str
    line: int          # the line of the doc where the command starts
    words: list
    mark: tuple        # (kind, reason) or None: run as written

    def where(self):
        return f"{self.doc}:{self.line}"


def split_comment(line):
    """(code, comment): the line without its shell comment, and the comment's text after '#'
    ('' where it has none). A '#' inside quotes or inside a word is no comment."""
    for found in re.finditer(r"(?:^|(?<=\s))#", line):
        try:
            shlex.split(line[:found.start()])
        except ValueError:   # an open quote: the '#' is inside it
            continue
        return line[:found.start()], line[found.end():].strip()
    return line, ""


def mark_of(comment, where, problems):
    """(kind, reason) where the comment is a mark, else None; a comment that begins with a mark's kind
    but gives no reason after a colon is a problem."""
    found = MARK.match(comment)
    if not found:
        return None
    kind, colon, reason = found.groups()
    if not colon or len(reason.split()) < MIN_REASON_WORDS:
        problems.append(f"{where}: `# {comment}` begins like a mark but gives no reason: write `# {kind}: <why>`")
        return None
    return kind, reason


def logical_lines(block, first_line):
    """(line number, text) of a shell block's lines, a line continued with a backslash joined to the next."""
    pending, start = "", None
    for number, text in enumerate(block.splitlines(), first_line):
        if start is None:
            start = number
        if text.endswith("\\"):
            pending += text[:-1] + " "
            continue
        yield start, pending + text
        pending, start = "", None
    if start is not None:
        yield start, pending


def doc_commands(doc, text, problems):
    """The commands of every shell block of one doc's text, each with its mark; `a && b` split (both
    have the line's mark), prompts dropped, `[--opt]` (optional) taken as given, `...` (any other options)
    kept. A malformed mark is added to problems."""
    out = []
    for fence in SHELL_FENCE.finditer(text):
        block_mark = None
        for number, line in logical_lines(fence.group(2), text.count("\n", 0, fence.start(2)) + 1):
            code, comment = split_comment(line)
            mark = mark_of(comment, f"{doc}:{number}", problems)
            if not code.strip():
                if not comment:      # a blank line ends a mark line's reach
                    block_mark = None
                elif mark:
                    block_mark = mark
                continue
            words = shlex.split(code)
            while words:
                cut = words.index("&&") if "&&" in words else len(words)
                if words[:cut]:
                    out.append(Command(doc, number, [w.strip("[]") if re.fullmatch(r"\[-[^ ]+\]", w) else w
                                                     for w in words[:cut]], mark or block_mark))
                words = words[cut + 1:]
    return out


def commands():
    """(the commands of every doc, the problems with their marks)."""
    problems = []
    return [c for doc in DOCS for c in doc_commands(doc, (REPO / doc).read_text(), problems)], problems


def shown(words):
    return shlex.join(words)


# ---- the checks ---------------------------------------------------------------------------------
def entry_point(name):
    found = [ep for ep in importlib.metadata.entry_points(group="console_scripts") if ep.name == name]
    assert found, f"{name}: no such command (no console script of that name is installed)"
    return found[0]


class ArgumentsParsed(Exception):
    """Raised by the stopped parser once it has parsed every argument."""


def parse_only(argv, program):
    """Calls program() (a console script's main, a script run as __main__) with sys.argv = argv and
    argparse's parse_args stopped once it has parsed them: nothing of the work runs. Fails with
    argparse's own message when an argument is not valid."""
    original = argparse.ArgumentParser.parse_args

    def stop(self, args=None, namespace=None):
        original(self, args, namespace)
        raise ArgumentsParsed

    err = io.StringIO()
    saved = sys.argv
    sys.argv = list(argv)
    argparse.ArgumentParser.parse_args = stop
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            program()
    except ArgumentsParsed:
        return
    except SystemExit as e:
        pytest.fail(f"{shown(argv)}: the arguments do not parse (exit {e.code}): {err.getvalue()[-1500:]}")
    finally:
        argparse.ArgumentParser.parse_args = original
        sys.argv = saved
    pytest.fail(f"{shown(argv)}: returned without parsing its arguments with argparse")


def check_files(words):
    """The repository files the command names (not the ones it writes) exist."""
    for before, word in zip(["", *words], words):
        if before in OUTPUT_FLAGS or word.startswith("-"):
            continue
        value = word.split("=", 1)[-1] if ":=" not in word else word.split(":=", 1)[1]
        if value.startswith(REPO_DIRS) or value.startswith((".venv/", "install/")):
            assert (REPO / value).exists(), f"{shown(words)}: {value} does not exist"


def check_console_script(words):
    if "..." in words:   # a fragment: `lgpf-eval ... --json`: its options exist
        ep = entry_point(words[0])
        out = subprocess.run([str(BIN / words[0]), "--help"], capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr
        for w in words[1:]:
            if w.startswith("--"):
                assert re.search(rf"(^|\s|,){re.escape(w.split('=')[0])}\b", out.stdout), f"{words[0]} has no {w}"
        return
    parse_only(words, entry_point(words[0]).load())


def check_python_script(words):
    script = REPO / words[1]
    assert script.is_file(), f"{words[1]} does not exist"
    if "argparse" not in script.read_text():   # positional sys.argv only: it compiles, its arguments are its own
        compile(script.read_text(), str(script), "exec")
        return
    parse_only([str(script), *words[2:]], lambda: runpy.run_path(str(script), run_name="__main__"))


ROS_CLI_SETUP = REPO / ".venv" / "opt" / "ros2cli" / "setup.bash"   # make setup installs it where it is shipped


@functools.cache
def ros_env():
    """The environment of a shell that sourced the ROS CLI's and the workspace's setup.bash (as a
    person on a ROS host has); os.environ where the ROS CLI is not installed."""
    base = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    if not ROS_CLI_SETUP.is_file():
        return base
    out = subprocess.run(["bash", "-c", f"set +u; source '{ROS_CLI_SETUP}'; source '{REPO}/install/setup.bash'; env -0"],
                         check=True, capture_output=True, timeout=60, env=base).stdout
    return dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)


def launch_arguments(package, launch_file):
    """The arguments the launch file declares: `ros2 launch --show-args` with the ROS CLI, else the
    quoted names in the file (its argument table) and the parameters of every parameter table it
    imports (its arguments named after a node's parameters): launch_ros, and so the file itself, does
    not import without the CLI's composition_interfaces."""
    path = REPO / "install" / package / "share" / package / "launch" / launch_file
    assert path.is_file(), f"{package}/{launch_file}: no such launch file in the workspace"
    if not ROS_CLI_SETUP.is_file():
        text = path.read_text()
        names = set(re.findall(r"['\"](\w+)['\"]", text))
        for module in re.findall(r"^from ([\w.]+) import .*\bparameter_table\b", text, re.M):
            names |= set(importlib.import_module(module).parameter_table())
        return names
    out = subprocess.run(["ros2", "launch", package, launch_file, "--show-args"], cwd=REPO,
                         capture_output=True, text=True, timeout=120, env=ros_env())
    assert out.returncode == 0, out.stderr[-1500:]
    return set(re.findall(r"^\s+'([^']+)':", out.stdout, re.M))


def fill_message(msg, values):
    """Sets msg's fields from values, as `ros2 topic pub` does (rosidl_runtime_py, which comes with the ROS CLI);
    where the CLI is not installed, field by field: an unknown field is refused, and a wrong type by the
    message's own setters (ROS_PYTHON_CHECK_FIELDS=1, as make test runs)."""
    try:
        from rosidl_runtime_py.set_message import set_message_fields
    except ModuleNotFoundError:
        for field, value in values.items():
            assert field in msg.get_fields_and_field_types(), f"{type(msg).__name__} has no field {field!r}"
            if isinstance(value, dict):
                fill_message(getattr(msg, field), value)
            else:
                setattr(msg, field, value)
        return
    set_message_fields(msg, values)


def check_ros(words):
    """ros2 run / launch / topic / param / bag, a node executable or module with --ros-args."""
    check_files(words)
    if words[0] != "ros2":   # .venv/bin/synth_node --ros-args ..., python -m lgpf_x.node --ros-args ...
        if words[0] == "python":
            assert words[1] == "-m" and importlib.util.find_spec(words[2]), f"{words[2]}: no such module"
        else:
            assert (REPO / words[0]).is_file(), f"{words[0]} does not exist"
        return
    verb = words[1]
    if verb == "run":
        package, exe = words[2], words[3]
        assert (REPO / "install" / package / "lib" / package / exe).is_file(), f"{package} has no executable {exe}"
    elif verb == "launch":
        declared = launch_arguments(words[2], words[3])
        given = {w.split(":=", 1)[0] for w in words[4:] if ":=" in w}
        assert given <= declared, f"{shown(words)}: {sorted(given - declared)} not declared ({sorted(declared)})"
    elif verb == "topic":
        assert words[2] == "pub"
        package, _, name = words[-2].partition("/")
        msg_type = getattr(importlib.import_module(f"{package}.msg"), name.split("/")[-1])
        fill_message(msg_type(), yaml.safe_load(words[-1]))
    elif verb == "param":
        assert words[2] == "set"
        from lgpf_bringup.processes import EXECUTABLES
        module = importlib.import_module(EXECUTABLES[words[3].rsplit("/", 1)[-1]][1][0])
        table = module.parameter_table()
        assert words[4] in table and table[words[4]].dynamic, f"{words[3]} has no dynamic parameter {words[4]}"
    elif verb == "bag":
        assert words[2] == "record"
        from lgpf_bringup.bag import swarm_topics
        pattern = re.compile(words[words.index("-e") + 1])
        missed = [t for t in swarm_topics(20) if not pattern.fullmatch(t)]
        assert not missed, f"the README's ros2 bag record filter misses {missed}"
        assert not pattern.fullmatch("/rosout") and not pattern.fullmatch("/robot_0/observation")
    else:
        pytest.fail(f"{shown(words)}: no check for `ros2 {verb}`")


def check(words):
    """What a marked command (not run) is checked for."""
    program = words[0]
    if program == "source":
        assert (REPO / words[1]).is_file(), f"{words[1]} does not exist"
    elif program == "make":
        targets = set(re.findall(r"^([\w-]+):", (REPO / "Makefile").read_text(), re.M))
        assert set(words[1:]) <= targets, f"make: no target {sorted(set(words[1:]) - targets)}"
    elif program == "colcon":
        assert (BIN / "colcon").is_file() and words[1] == "build"
    elif program == "python" and words[1].startswith("benchmarks/"):
        check_python_script(words)
    elif program == "sudo":
        assert words[1:3] == ["-E", ".venv/bin/python"] and words[3:5] == ["-m", "pytest"]
        check_files(words)
        marker = words[words.index("-m", 5) + 1]
        assert marker in (REPO / "pytest.ini").read_text(), f"pytest marker {marker} is not registered"
    elif program.startswith("lgpf-"):
        check_files(words)
        check_console_script(words)
    else:
        check_ros(words)


RUN_TIMEOUT_S = 300   # an unmarked command that runs longer wants a `# long run: ...` mark


def run(words, workdir):
    """Runs an unmarked command as written (in workdir: what it writes lands there)."""
    try:
        if words[0] == "source":
            assert (REPO / words[1]).is_file(), f"{words[1]} does not exist"
            out = subprocess.run(["bash", "-c", f"source {shlex.quote(words[1])}"], cwd=REPO, capture_output=True,
                                 text=True, timeout=60)
        else:
            check_files(words)
            argv = [str(BIN / words[0]) if (BIN / words[0]).is_file() else words[0], *words[1:]]
            out = subprocess.run(argv, cwd=workdir, capture_output=True, text=True, timeout=RUN_TIMEOUT_S,
                                 env=ros_env())
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"{shown(words)}: still running after {e.timeout:g} s (stopped): a long run wants the "
                    f"README's `# long run: <why>` mark")
    except OSError as e:
        pytest.fail(f"{shown(words)}: cannot run: {e}")
    assert out.returncode == 0, f"{shown(words)} exited {out.returncode}:\n{out.stdout[-1500:]}\n{out.stderr[-1500:]}"


def workdir_beside_the_repository(tmp_path):
    """A working directory that sees the repository's inputs (config/, ...) and keeps what a command
    writes (out/, runs/, r.png: never the repository's own)."""
    for name in ("config", "src", "scripts", "examples", "docs", "install", ".venv"):
        (tmp_path / name).symlink_to(REPO / name)
    return tmp_path


def test_every_readme_command_runs_or_is_checked(tmp_path, capsys):
    cmds, problems = commands()
    assert len(cmds) > 50, f"only {len(cmds)} commands found in {DOCS}"
    workdir = workdir_beside_the_repository(tmp_path)
    ran, without_cli, checked, failures = [], [], {kind: [] for kind in MARKS}, list(problems)
    for cmd in cmds:
        line = shown(cmd.words)
        try:
            if cmd.mark is None and cmd.words[0] == "ros2" and not ROS_CLI_SETUP.is_file():
                check_ros(cmd.words)   # no ros2 to run it with: checked as a marked one is
                without_cli.append(cmd)
            elif cmd.mark is None:
                run(cmd.words, workdir)
                ran.append(cmd)
            else:
                check(cmd.words)
                checked[cmd.mark[0]].append(cmd)
        except (AssertionError, pytest.fail.Exception) as e:
            how = "checked (marked " + cmd.mark[0] + ")" if cmd.mark else "run as written (no mark)"
            failures.append(f"{cmd.where()}: {line}\n    {how}: {str(e).splitlines()[0] if str(e) else e!r}\n{e}")
    with capsys.disabled():
        print(f"\nREADME commands: {len(cmds)}; run as written {len(ran)}, checked for arguments only "
              f"{sum(map(len, checked.values())) + len(without_cli)}, failed {len(failures)}, skipped 0")
        for kind, marked in checked.items():
            docs = sorted({c.doc for c in marked})
            print(f"  checked, marked `# {kind}: ...` ({MARKS[kind]}): {len(marked)}"
                  + (f" in {', '.join(docs)}" if docs else ""))
        if without_cli:
            print(f"  unmarked but checked only, as the ROS CLI is not installed ({ROS_CLI_SETUP}): {len(without_cli)}")
    assert not failures, "\n".join(failures)
    assert ran and any(checked.values())


def test_marks_are_read_as_the_readme_says():
    """A trailing mark marks its line, a mark line the commands below it up to a blank line, a trailing mark
    wins over a mark line's, a '#' inside quotes is no comment, and a mark without a reason is a problem."""
    text = "\n".join([
        "```bash",
        "lgpf-synth \"a #1 star\" -k 10          # the built-in synthesizer",
        "lgpf-up --robots 6 --prompt x   # long run: a whole graph until it forms",
        "# ROS host: each runs until Ctrl-C",
        "ros2 run a b",
        "colcon build && source install/setup.bash",
        "lgpf-eval --episodes 100 \\",
        "    --robots 10                  # long run: 100 episodes",
        "",
        "lgpf-synth x -k 10",
        "ros2 run c d                    # ROS host only",
        "make lock                       # network:",
        "```", "", "```text", "lgpf-never-run", "```", ""])
    problems = []
    got = [(c.line, c.words, c.mark and c.mark[0]) for c in doc_commands("X.md", text, problems)]
    assert got == [
        (2, ["lgpf-synth", "a #1 star", "-k", "10"], None),
        (3, ["lgpf-up", "--robots", "6", "--prompt", "x"], "long run"),
        (5, ["ros2", "run", "a", "b"], "ROS host"),
        (6, ["colcon", "build"], "ROS host"),
        (6, ["source", "install/setup.bash"], "ROS host"),
        (7, ["lgpf-eval", "--episodes", "100", "--robots", "10"], "long run"),
        (10, ["lgpf-synth", "x", "-k", "10"], None),
        (11, ["ros2", "run", "c", "d"], None),
        (12, ["make", "lock"], None),
    ], got
    assert len(problems) == 2 and problems[0].startswith("X.md:11: `# ROS host only`") \
        and problems[1].startswith("X.md:12: `# network:`"), problems
