"""The hand-written stub of the Rust extension (``inchworm/_native.pyi``) matches the built
extension: ``mypy.stubtest`` compares every class, method, function, parameter name, kind and
default of the two, and fails on any difference."""

import subprocess
import sys

# The package's own Python modules and gymnasium are not what is compared (the tests cover
# them) and take most of mypy's time: skip them.
CONFIG = """\
[mypy]
[mypy-gymnasium.*,inchworm.*]
follow_imports = skip
"""


def test_the_stub_matches_the_extension(tmp_path):
    config = tmp_path / "stubtest.ini"
    config.write_text(CONFIG)
    result = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "inchworm._native", "--mypy-config-file", str(config)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
    )
    assert result.returncode == 0, f"the stub and the extension disagree:\n{result.stdout}\n{result.stderr}"
