"""Every Python block of the README runs as it stands, from the data folder (RQV_DATA_DIR), each in its own
process under a timeout: VTK blocks with /usr/bin/python3 and rayqueryvolume importable, the ParaView block
(paraview.simple) with pvpython and the plugin on PV_PLUGIN_PATH, as `./rqv python` and `./rqv pvpython`
run them. A block passes when it exits 0 with nothing on stderr that reads as an error."""
import os
import re
import subprocess
import sys
import tempfile
import unittest

README = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "README.md")
DATA = os.environ.get("RQV_DATA_DIR", "")


def blocks():
    with open(README) as f:
        text = f.read()
    return re.findall(r"```python\n(.*?)```", text, re.S)


class Readme(unittest.TestCase):
    def test_there_are_blocks(self):
        self.assertGreaterEqual(len(blocks()), 4)

    def test_every_block_runs(self):
        for i, code in enumerate(blocks()):
            paraview = "paraview.simple" in code
            with self.subTest(block=i, paraview=paraview):
                with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
                    f.write(code)
                env = dict(os.environ)
                if paraview:
                    plugin = os.environ.get("RQV_PARAVIEW_PLUGIN")
                    if not plugin:
                        self.fail("RQV_PARAVIEW_PLUGIN is not set: the ParaView block cannot be run")
                    env["PV_PLUGIN_PATH"] = os.path.dirname(plugin)
                    preload = os.environ.get("RQV_PARAVIEW_PRELOAD", "")
                    if preload:
                        env["LD_PRELOAD"] = preload
                    command = [os.environ.get("RQV_PVPYTHON", "pvpython"), "--force-offscreen-rendering", f.name]
                else:
                    command = [sys.executable, f.name]
                p = subprocess.run(command, cwd=DATA, env=env, capture_output=True, text=True, timeout=300)
                os.unlink(f.name)
                self.assertEqual(p.returncode, 0, p.stdout[-2000:] + p.stderr[-3000:])
                self.assertNotRegex(p.stderr, r"ERR\||Traceback|Segmentation", p.stderr[-3000:])
                print("block %d:" % i, p.stdout.strip()[-300:], flush=True)


if __name__ == "__main__":
    unittest.main()
