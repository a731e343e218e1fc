"""The limbwave Python module against the command it mirrors (ctest: python_module).

Each check compares with something independent of the bindings: `limbwave run --no-timing`'s
record, `limbwave map`'s G.npy and classes.npy, and the loader's own FILE:LINE:COL report.
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import limbwave

SRC = os.environ["LIMBWAVE_SOURCE_DIR"]
BIN = os.environ["LIMBWAVE_BIN"]
FIG2 = os.path.join(SRC, "assets", "scenarios", "fig2_falling_ball.yaml")


class Module(unittest.TestCase):
    def test_bad_input_raises_with_positions(self):
        with self.assertRaises(limbwave.ScenarioError) as ctx:
            limbwave.load_scenario(FIG2, sets=["planner.r=1", "world.duration=-1"])
        e = ctx.exception
        self.assertIsInstance(e, ValueError)
        self.assertIn("--set:1:11: planner.r must be >= 2", str(e))
        self.assertEqual([d[:3] for d in e.diagnostics], [("--set", 1, 11), ("--set", 2, 16)])
        self.assertEqual(limbwave.validate(FIG2), [])
        with self.assertRaises(ValueError):
            limbwave.run_trial(limbwave.load_scenario(FIG2), "no-such-controller")

    def test_trial_record_is_the_commands(self):
        # The same trial through `limbwave run --no-timing`: every member but timing, equal.
        sc = limbwave.load_scenario(FIG2)
        rec = limbwave.run_trial(sc, "gcm-h2")
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "r.json")
            subprocess.run([BIN, "run", "--scenario", FIG2, "--controller", "gcm-h2", "--no-timing", "--out", out],
                           check=True, stdout=subprocess.DEVNULL)
            with open(out) as f:
                cmd = json.load(f)
        self.assertEqual(limbwave.run(FIG2, "gcm-h2")["outcome"], rec["outcome"])  # the path form
        rec.pop("timing", None)
        for key in ("overrides", "controller_path"):
            rec.pop(key, None)
            cmd.pop(key, None)
        self.assertEqual(rec, cmd)
        self.assertEqual(rec["outcome"], "caught")

    def test_map_arrays_are_the_commands_npy(self):
        sc = limbwave.load_scenario(FIG2, sets=["planner.space=H2"])
        m = limbwave.build_map(sc)
        self.assertTrue(m.ok, m.reason)
        with tempfile.TemporaryDirectory() as d:
            subprocess.run([BIN, "map", "--scenario", FIG2, "--space", "H2", "--out", d], check=True,
                           stdout=subprocess.DEVNULL)
            G = np.load(os.path.join(d, "G.npy"))
            C = np.load(os.path.join(d, "classes.npy"))
            T = np.loadtxt(os.path.join(d, "trajectory.csv"), delimiter=",", skiprows=1)
        self.assertEqual(m.G.shape, G.shape)
        np.testing.assert_array_equal(m.G, G)  # the same float32 bits (NaN where NaN)
        np.testing.assert_array_equal(m.classes, C)
        # trajectory.csv prints 10 significant digits: equal to that precision.
        np.testing.assert_allclose(m.trajectory, T, rtol=1e-9, atol=1e-12)
        # b is the solver's padded workspace, viewed without a copy and kept alive by the view.
        b = m.b
        self.assertFalse(b.flags.writeable)
        self.assertFalse(b.flags.owndata)
        inner = b[0, 1:-1, 1:-1][: G.shape[0], : G.shape[1]]
        del m
        finite = np.isfinite(G)
        np.testing.assert_array_equal(inner[finite], G[finite])

    def test_bench_returns_the_summary(self):
        with tempfile.TemporaryDirectory() as d:
            s = limbwave.bench(["free-fall"], ["pf-khatib", "test-hold"], out=os.path.join(d, "c"), trials=2,
                               seed=1, jobs=1, sets=["world.duration=0.2"], progress=False)
            with open(os.path.join(d, "c", "summary.json")) as f:
                self.assertEqual(s, json.load(f))
        self.assertEqual(sorted(g["controller"] for g in s["groups"]), ["pf-khatib", "test-hold"])
        self.assertTrue(all(g["trials"] == 2 for g in s["groups"]))


class PythonController(unittest.TestCase):
    """The `python` plugin: a Python policy in the same Bullet world, through the same motors."""

    def run_cmd(self, config, scenario=FIG2):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "r.json")
            p = subprocess.run([BIN, "run", "--scenario", scenario, "--controller", "python", "--config", json.dumps(config),
                                "--out", out], capture_output=True, text=True, cwd=SRC)
            rec = json.load(open(out)) if os.path.exists(out) else None
        return p, rec

    def test_example_policy_catches_the_falling_ball(self):
        # The outcome is Bullet's contact of the hand with the ball, as for every controller.
        p, rec = self.run_cmd({"class": "policies.intercept.Intercept", "path": "benchmarks"})
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(rec["outcome"], "caught", rec["reason"])
        self.assertEqual(rec["contact"]["link"], "hand")
        self.assertEqual(rec["controller"], "python")

    def test_policy_errors_end_the_trial_with_the_message(self):
        here = os.path.dirname(os.path.abspath(__file__))
        p, rec = self.run_cmd({"class": "policies_for_tests.Raises", "path": here})
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(rec["outcome"], "controller-error")
        self.assertIn("failing on purpose at t = 0.06", rec["reason"])
        p, rec = self.run_cmd({"class": "policies_for_tests.NotANumber", "path": here})
        self.assertEqual(rec["outcome"], "controller-error")
        self.assertIn("the command's q is not finite", rec["reason"])
        # A reset() that raises is bad input with the Python message (it once crashed the trial
        # process: the policy's objects were released without the interpreter's lock).
        p, rec = self.run_cmd({"class": "policies_for_tests.RaisesInReset", "path": here})
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertIn("KeyError: 'no_such_key'", p.stderr)
        self.assertNotIn("SIGSEGV", p.stderr)
        # A class that cannot be imported is bad input: exit 2, nothing run.
        p, rec = self.run_cmd({"class": "no_such_module.X"})
        self.assertEqual(p.returncode, 2)
        self.assertIn("No module named 'no_such_module'", p.stderr)
        p, rec = self.run_cmd({"path": "benchmarks"})
        self.assertEqual(p.returncode, 2)
        self.assertIn('config needs "class"', p.stderr)

    def test_from_the_python_module_too(self):
        # run_trial forks this (Python) process: the plugin finds the interpreter already running.
        sc = limbwave.load_scenario(FIG2)
        cwd = os.getcwd()
        os.chdir(SRC)
        try:
            rec = limbwave.run_trial(sc, "python", config=json.dumps({"class": "policies.intercept.Intercept", "path": "benchmarks"}))
        finally:
            os.chdir(cwd)
        self.assertEqual(rec["outcome"], "caught", rec["reason"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
