"""`python -m export <command>`: the one command line; every command has a documented --help."""

import importlib
import subprocess
import sys

import pytest

from export import cli, paths

PIPELINE = ["body", "fixtures", "corpus", "train", "recognizer", "evaluate", "bundle", "bench", "official convert"]


def test_help_lists_the_pipeline_in_order():
    out = subprocess.run([sys.executable, "-m", "export", "--help"], cwd=paths.REPO, capture_output=True, text=True,
                         check=True).stdout
    lines = [ln.strip() for ln in out.splitlines()]
    named = [c for ln in lines for c in cli.COMMANDS if ln.startswith(c + "  ")]
    assert named == list(cli.COMMANDS)
    assert [c for c in named if c in PIPELINE] == PIPELINE
    for c in cli.COMMANDS.values():
        assert f"({c.module.replace('.', '/')}.py)" in out


@pytest.mark.parametrize("name", list(cli.COMMANDS))
def test_every_command_documents_itself(name, capsys):
    module = importlib.import_module(cli.COMMANDS[name].module)
    with pytest.raises(SystemExit) as e:
        module.main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: python -m export {name} ")
    assert len(out.splitlines()) > 3  # a description or options beyond the usage line


def test_commands_dispatch_and_unknown_ones_fail(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["official", "convert", "--help"])
    assert e.value.code == 0 and "usage: python -m export official convert" in capsys.readouterr().out
    assert cli.main(["official", "--help"]) == 0 and "official synthetic" in capsys.readouterr().out
    assert cli.main(["no-such-command"]) == 2
    assert "unknown command 'no-such-command'" in capsys.readouterr().err
    assert cli.main([]) == 2
