"""Rooms with one job: the command's wrapper turns a user's broken scene into one line and status 2;
the strict YAML reading gives the same one-line refusals to a config file and to a --config value;
the analysis frames load no matplotlib (a benchmark that names its schemes draws nothing)."""
import subprocess
import sys
import types

import pytest

from sphstudy import __main__ as command
from sphstudy.scenes import SceneEntryPointError
from sphstudy.study import strict_yaml
from sphstudy.study.configs import ConfigError, read_config_text, read_configs


def _cli_raising(monkeypatch, error):
    """``sphstudy.cli`` replaced by a module whose ``main`` raises ``error`` (as importing the real
    one raises a broken scene's error while the scene registry is built)."""
    def main():
        raise error

    monkeypatch.setitem(sys.modules, "sphstudy.cli", types.SimpleNamespace(main=main))


def test_a_broken_scene_is_one_line_and_status_2(monkeypatch, capsys):
    text = ("scene entry point 'notone = own_notone:notone' (group sphstudy.scenes) of own 1.0: names "
            "<function notone>, not a sphstudy.scenes.base.Scene (a subclass of it, or an instance)")
    _cli_raising(monkeypatch, SceneEntryPointError(text))
    assert command.main() == 2
    assert capsys.readouterr().err == f"sphstudy: {text}\n"


def test_a_subclass_of_the_broken_scene_error_is_one_line_too(monkeypatch, capsys):
    class Narrower(SceneEntryPointError):
        pass

    _cli_raising(monkeypatch, Narrower("scene entry point 'x = y:z': cannot be imported"))
    assert command.main() == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_another_import_error_is_not_hidden(monkeypatch):
    """A missing library is a broken installation, not bad input: its traceback stays."""
    _cli_raising(monkeypatch, ModuleNotFoundError("No module named 'numba'"))
    with pytest.raises(ModuleNotFoundError, match="numba"):
        command.main()


DUPLICATE = "duplicate key 'a' (first at line 1); give each key once"
OCTAL = ("021 is read as 17 by YAML 1.1 (PyYAML, Snakemake) but as 21 by YAML 1.2; write it so both "
         "read it alike (e.g. 21, 0.001, 1.0e-3, 60.0, true) or quote it as text")


@pytest.mark.parametrize("text, words", [("a: 1\nb: 2\na: 3\n", f"line 3: {DUPLICATE}"),
                                         ("b: 2\nn: 021\n", f"line 2: {OCTAL}")])
def test_a_strict_refusal_reads_alike_from_the_loader_text_and_a_file(tmp_path, text, words):
    """The loader's own error names the line; a config's, from text or a file, is that line as a
    ConfigError, word for word."""
    with pytest.raises(strict_yaml.StrictYamlError) as from_loader:
        strict_yaml.load(text)
    with pytest.raises(ConfigError) as from_text:
        read_config_text(text)
    (tmp_path / "c.yaml").write_text(text)
    with pytest.raises(ConfigError) as from_file:
        read_configs([tmp_path / "c.yaml"])
    assert str(from_loader.value) == words
    assert str(from_text.value) == str(from_file.value) == f"config {words}"


@pytest.mark.parametrize("value, words", [("{a: 1, a: 3}", DUPLICATE), ("{n: 021}", OCTAL)])
def test_a_config_value_is_read_as_strictly_as_a_file(value, words):
    """--config fixed={n: 021} (Snakemake hands the braces over as text) is refused as the same
    line in a file is."""
    with pytest.raises(ConfigError) as caught:
        read_configs([], {"fixed": value})
    assert str(caught.value) == f"config line 1: {words}"


def test_yaml_that_is_not_yaml_stays_yaml_s_error():
    """Text that is not YAML is yaml's own error, which the config names with its place."""
    import yaml

    with pytest.raises(yaml.YAMLError):
        strict_yaml.load("name: [x\n")
    with pytest.raises(ConfigError, match=r"^--config name: line 2 not YAML"):
        read_config_text("name: [x\n", where="--config name")


def test_the_analysis_frames_load_no_matplotlib():
    """The frames (and the scheme names a benchmark reads) are apart from the drawing."""
    script = ("import sys\nimport sphstudy.study.analysis\n"
              "print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib'))")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"
