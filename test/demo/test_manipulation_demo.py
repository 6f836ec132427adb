#!/usr/bin/python3
"""The headless manipulation demo as a user runs it: `bash scripts/run_manipulation_demo.sh` without a DISPLAY (here
with --no-build, in the workspace under test) must end by itself with exit status 0 and without an error banner
("has died", "REQUIRED process", a traceback), after every stage it prints: the rod carried from straight to the
start (0.6, 0.3, 0.1) L without a snap, on its branch with m(0).z < -A/L; the straight gripper motion previewed
(the default goal, the start turned by -1.5 rad about z, in 40 steps: it snaps at an interior pose, releasing more
than 1e-3 J); the plan (previewed safe); the gripper half way and at the goal with the rod in the planned goal
equilibrium. A goal beyond the rod's reach must fail (exit 2).
"""
import os
import re
import subprocess
import sys
import unittest

import rospkg
import rostest

PKG = "helix_rod"
SCRIPT = os.path.join(rospkg.RosPack().get_path(PKG), "scripts", "run_manipulation_demo.sh")


def run(*args):
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    proc = subprocess.run(["bash", SCRIPT, "--no-build"] + list(args), stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, env=env, timeout=200)
    return proc.returncode, proc.stdout


class TestManipulationDemo(unittest.TestCase):
    def test_1_clean_headless_run(self):
        rc, out = run("rate:=40")
        self.assertEqual(rc, 0, "the headless manipulation demo exited %d:\n%s" % (rc, out))
        for banner in ("has died", "REQUIRED process", "Traceback"):
            self.assertNotIn(banner, out, "error banner %r in the output:\n%s" % (banner, out))
        stages = [l.split("[stage] ", 1)[1] for l in out.splitlines() if "[stage] " in l]
        self.assertEqual([s.split(":", 1)[0] for s in stages], ["start", "preview", "plan", "following", "goal"], out)
        m = re.search(r"every one after it stable without a snap.*m\(0\)\.z = (\S+) A/L", stages[0])
        self.assertTrue(m, stages[0])
        self.assertLess(float(m.group(1)), -1.0, "the approach ended on another branch: " + stages[0])
        m = re.search(r"^preview: the straight gripper motion snaps at pose (\d+) of 40 .*releasing (\S+) J", stages[1])
        self.assertTrue(m, stages[1])
        self.assertGreater(int(m.group(1)), 2, "not an interior snap: " + stages[1])
        self.assertGreater(float(m.group(2)), 1e-3, "not a well-separated snap: " + stages[1])
        self.assertIn("previewed safe", stages[2])
        m = re.search(r"base force within (\S+) N of the plan's", stages[4])
        self.assertTrue(m, stages[4])
        self.assertLess(float(m.group(1)), 1e-6)
        self.assertIn("manipulation demo done: 1 loops", out)

    def test_2_goal_beyond_reach_fails(self):
        rc, out = run("goal:=[1.1, 0.0, 0.0]")
        self.assertNotEqual(rc, 0, "a goal beyond the reach must fail the demo:\n" + out)
        self.assertIn("reach", out)


if __name__ == "__main__":
    rostest.rosrun(PKG, "test_manipulation_demo", TestManipulationDemo, sys.argv)
