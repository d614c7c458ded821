"""Bad flags and bad numbers are refused, never mapped to a default (issue: "nothing silently
wrong"). Runs the real `offsite` binary (OFFSITE_BIN) on the `tiny` scene.

- FlagWalk: every numeric flag of every command, as its --help lists it (NUMBER, INT, UINT,
  FLOAT, LIST), with values no flag takes (nan, inf, "", abc, 1e400), negative values (but
  for the flags below that take them) and 0 (for the flags below where 0 is invalid): exit 1
  or 2, the flag named on stderr, and no output folder. A new flag is covered without
  editing this file.
- OutEmpty: `--out ""` is refused by every command that has --out, and nothing is written
  into the working folder.
- Seeds: --seed -1 and --seed 99999999999999999999 are refused, not wrapped.
- SafetyTypos: `plan` with each safety flag (ceiling, no-fly radius, minimum altitude) at
  invalid values writes no plan; valid values do, and plan.json carries them.
- JsonOverflow: 1e400 in a scene.json's roi or a views.json's yaw_deg names the file and key.
- ImplausibleSize: a mesh in millimetres loaded as metres warns and names unit_scale, and
  its proxy fails in the `error: <file>:` form naming unit_scale.
- HarnessFlags: run_benchmark, ablate and nightly refuse bad numbers in one line, exit 2.
- SatelliteWorldFile: `satellite` writes its world file's CRS beside it (satellite.prj), and
  `heights --world-file` reads it: the heights equal those with --georef georef.json.
- ProxyFormats: `proxy --footprints` on the Kawasaki GeoPackage writes the proxy.json of the
  GeoJSON (but for its source); a file GDAL cannot read is `error: <file>: ...`, exit 1,
  no output folder.
"""

import json
import os
import re
import shutil
import subprocess
import tempfile
import unittest

BIN = os.environ.get("OFFSITE_BIN", "")
SOURCE = os.environ.get("OFFSITE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))

# Each command's positional arguments and the flags it needs to get as far as its flags'
# checks. None of the inputs below need to exist: every flag is checked before a plan,
# render or MVS folder is read (and before anything is written).
BASES = {
    "plan": (["tiny"], {}),
    "render": (["tiny", "no-plan"], {}),
    "mvs": (["no-render"], {}),
    "fuse": (["no-mvs"], {}),
    "evaluate": (["no-reconstruction.ply", "tiny"], {}),
    "export": (["no-plan"], {"--format": "qgc"}),
    "proxy": (["tiny"], {}),
    "satellite": (["tiny"], {}),
    "heights": ([], {"--footprints": "no.geojson", "--image": "no.png"}),
    "coverage": (["tiny", "no-plan"], {"--width": "64", "--height": "48"}),
    "picture": (["tiny", "no-plan"], {}),
    "scene": (["export", "tiny"], {}),
}

# Flags that take negative values (angles, coordinates, "skip" markers, the format's cap).
NEGATIVE_OK = {
    ("picture", "--yaw-deg"), ("picture", "--pitch-deg"),
    ("satellite", "--lat"), ("satellite", "--lon"), ("satellite", "--sun-azimuth-deg"),
    ("heights", "--lat"), ("heights", "--lon"), ("heights", "--sun-azimuth-deg"),
    ("proxy", "--default-height"),  # < 0: footprints without a height are skipped
}
# Flags for which -5 is wrong but another negative is right (-1 = the format's cap).
NEGATIVE_VALUE = {("export", "--max-waypoints"): "-5"}

# Flags where 0 is invalid (0 means "all cores", "none" or "the default" for the others).
ZERO_INVALID = {
    ("plan", "--view-distance"),
    ("render", "--width"), ("render", "--height"), ("render", "--focal-mm"),
    ("render", "--sensor-mm"), ("render", "--msaa"), ("render", "--every"),
    ("render", "--jpeg-quality"),
    ("mvs", "--num-sources"),
    ("fuse", "--min-views"),
    ("evaluate", "--max-gt-samples"), ("evaluate", "--image-size"), ("evaluate", "--thresholds"),
    ("export", "--speed-mps"), ("export", "--battery-min"), ("export", "--max-altitude-m"),
    ("proxy", "--cell"), ("proxy", "--storey-height"),
    ("satellite", "--gsd"), ("satellite", "--sun-elevation-deg"),
    ("heights", "--sun-elevation-deg"),
    ("coverage", "--width"), ("coverage", "--height"), ("coverage", "--max-samples"),
    ("coverage", "--d-max"), ("coverage", "--thresholds"),
    ("picture", "--width"), ("picture", "--height"), ("picture", "--point-px"),
    ("picture", "--line-px"), ("picture", "--pitch-deg"),
}

NEVER_VALID = ["nan", "inf", "-inf", "", "abc", "1e400", "1,2"]
NUMERIC_TYPES = {"NUMBER", "INT", "UINT", "FLOAT", "LIST"}


def run(args, cwd=None):
    return subprocess.run([BIN] + args, capture_output=True, text=True, cwd=cwd, timeout=300)


def commands():
    """The command names `offsite --help` lists."""
    out = run(["--help"]).stdout
    return re.findall(r"^  (\w[\w-]*)\s", out.split("commands:", 1)[1], re.M)


def numeric_flags(command):
    """{flag: type} of the numeric flags of `offsite <command> --help`."""
    args = [command] + (["export"] if command == "scene" else []) + ["--help"]
    out = run(args).stdout
    flags = {}
    for m in re.finditer(r"^\s+(?:-\w,\s*)?(--[\w-]+)(?:,\s*-\w)?\s+([A-Z]+)\b", out, re.M):
        if m.group(2) in NUMERIC_TYPES:
            flags[m.group(1)] = m.group(2)
    return flags


class CliFlagsTest(unittest.TestCase):
    def setUp(self):
        if not BIN or not os.access(BIN, os.X_OK):
            self.skipTest("OFFSITE_BIN is not an executable")
        self.tmp = tempfile.mkdtemp(prefix="offsite-cli-")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def argv(self, command, out, override):
        positionals, base = BASES[command]
        flags = dict(base)
        flags.update(override)
        argv = [command] + positionals
        for k, v in flags.items():
            argv += [k, v]
        return argv + ["--out", out]

    def assertRefused(self, argv, flag, out):
        r = run(argv, cwd=self.tmp)
        what = "offsite %s\nstderr: %s" % (" ".join(repr(a) for a in argv), r.stderr[-800:])
        self.assertIn(r.returncode, (1, 2), what)
        self.assertIn(flag, r.stderr, what)
        self.assertNotIn("error: internal", r.stderr, what)
        self.assertFalse(os.path.exists(out), what + "\n%s was created" % out)

    def test_FlagWalk(self):
        names = commands()
        self.assertIn("plan", names)
        walked = 0
        for command in names:
            flags = numeric_flags(command)
            if flags:
                self.assertIn(command, BASES, "%s has numeric flags %s: add it to BASES" % (command, sorted(flags)))
            for flag in sorted(flags):
                values = list(NEVER_VALID)
                if (command, flag) not in NEGATIVE_OK:
                    values.append(NEGATIVE_VALUE.get((command, flag), "-5"))
                if (command, flag) in ZERO_INVALID:
                    values.append("0")
                for value in values:
                    if flags[flag] == "LIST" and value == "1,2":
                        continue  # a list
                    with self.subTest(command=command, flag=flag, value=value):
                        out = os.path.join(self.tmp, "out")
                        self.assertRefused(self.argv(command, out, {flag: value}), flag, out)
                        walked += 1
        # Every command the issue names has its numeric flags walked.
        for command in ("plan", "render", "mvs", "evaluate", "export", "proxy", "satellite", "heights",
                        "coverage", "fuse"):
            self.assertTrue(numeric_flags(command), command)
        self.assertGreater(walked, 300)

    def test_OutEmpty(self):
        for command in commands():
            args = [command] + (["export"] if command == "scene" else []) + ["--help"]
            if "--out" not in run(args).stdout or command not in BASES:
                continue
            with self.subTest(command=command):
                positionals, base = BASES[command]
                argv = [command] + positionals + [x for kv in base.items() for x in kv] + ["--out", ""]
                r = run(argv, cwd=self.tmp)
                self.assertEqual(r.returncode, 2, r.stderr)
                self.assertIn("--out", r.stderr)
                self.assertIn("must not be empty", r.stderr)
                self.assertEqual(os.listdir(self.tmp), [])

    def test_Seeds(self):
        for command in ("plan", "proxy", "satellite", "evaluate", "coverage"):
            for seed in ("-1", "99999999999999999999", "18446744073709551616", "1.5"):
                with self.subTest(command=command, seed=seed):
                    out = os.path.join(self.tmp, "out")
                    self.assertRefused(self.argv(command, out, {"--seed": seed}), "--seed", out)

    def test_SafetyTypos(self):
        # The issue asks for NY-1; it takes an hour at the standard preset, so this plans the
        # `tiny` scene: the flags are checked before the scene's size matters.
        bad = {
            "--max-altitude": ["-120", "nan", "abc", "", "inf"],
            # 0 and 0.5: a clearance below a drone's own size and position error (1 m).
            "--nofly-radius": ["-3", "0", "0.5", "nan", "abc", "", "inf"],
            "--min-altitude": ["-120", "nan", "abc", "", "inf"],
        }
        for flag, values in bad.items():
            for value in values:
                with self.subTest(flag=flag, value=value):
                    out = os.path.join(self.tmp, "plan")
                    r = run(["plan", "tiny", "--planner", "nadir", flag, value, "--out", out])
                    self.assertIn(r.returncode, (1, 2), r.stderr)
                    self.assertIn(flag, r.stderr)
                    self.assertFalse(os.path.exists(out), "%s %s wrote %s" % (flag, value, out))
        # A ceiling below the minimum altitude is refused too, naming both flags.
        out = os.path.join(self.tmp, "plan")
        r = run(["plan", "tiny", "--planner", "nadir", "--min-altitude", "50", "--max-altitude", "40",
                 "--out", out])
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("--max-altitude", r.stderr)
        self.assertIn("--min-altitude", r.stderr)
        self.assertFalse(os.path.exists(out))
        # Valid values plan, and plan.json carries them (the check above is not a refusal of
        # every value).
        r = run(["plan", "tiny", "--planner", "nadir", "--max-altitude", "120", "--nofly-radius", "6",
                 "--min-altitude", "9", "--out", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(out, "plan.json")) as f:
            nofly = json.load(f)["parameters"]["nofly"]
        self.assertEqual(nofly, {"radius_m": 6, "min_altitude_m": 9, "max_altitude_m": 120})

    def test_JsonOverflow(self):
        scene_dir = os.path.join(SOURCE, "scenes", "tiny")
        with open(os.path.join(scene_dir, "scene.json")) as f:
            scene = json.load(f)
        self.assertIn("roi", scene)
        # A copy of tiny's scene.json beside its files, with one roi number too large.
        copy = os.path.join(self.tmp, "scene")
        shutil.copytree(scene_dir, copy)
        path = os.path.join(copy, "scene.json")
        scene["roi"]["max"][1] = 7.0
        text = json.dumps(scene, indent=2).replace("7.0", "1e400", 1)
        self.assertIn("1e400", text)
        with open(path, "w") as f:
            f.write(text)
        r = run(["scene", "info", path])
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("error: %s: roi.max[1]: number out of range" % path, r.stderr)
        self.assertNotIn("internal", r.stderr)
        # A views.json with one yaw too large, read by `render` before anything is written.
        plan = os.path.join(self.tmp, "plan")
        r = run(["plan", "tiny", "--planner", "nadir", "--out", plan])
        self.assertEqual(r.returncode, 0, r.stderr)
        views_path = os.path.join(plan, "views.json")
        with open(views_path) as f:
            text = f.read()
        text, n = re.subn(r'("yaw_deg":\s*)[-0-9.eE+]+', r"\g<1>1e400", text, count=1)
        self.assertEqual(n, 1)
        with open(views_path, "w") as f:
            f.write(text)
        out = os.path.join(self.tmp, "render")
        r = run(["render", "tiny", plan, "--width", "64", "--height", "48", "--out", out])
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertRegex(r.stderr, r"error: %s: views\[0\]\.yaw_deg: number out of range" % re.escape(views_path))
        self.assertFalse(os.path.exists(out))

    def test_ImplausibleSize(self):
        # A 40 m x 25 m box 12 m high, written in millimetres.
        path = os.path.join(self.tmp, "box_mm.obj")
        x, y, z = 40000, 25000, 12000
        corners = [(a, b, c) for c in (0, z) for b in (0, y) for a in (0, x)]
        faces = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]
        with open(path, "w") as f:
            for c in corners:
                f.write("v %d %d %d\n" % c)
            for q in faces:
                f.write("f %d %d %d\nf %d %d %d\n" % (q[0], q[1], q[2], q[0], q[2], q[3]))
        r = run(["scene", "info", path])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("implausible", r.stderr)
        self.assertIn("unit_scale", r.stderr)
        self.assertIn(path, r.stderr)
        # Its proxy would need a height map of billions of cells: an error in the
        # `error: <file>:` form that names unit_scale, and nothing written.
        out = os.path.join(self.tmp, "proxy")
        r = run(["proxy", path, "--out", out])
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("error: %s: height map:" % path, r.stderr)
        self.assertIn("unit_scale", r.stderr)
        self.assertFalse(os.path.exists(out))
        # The same box in metres: no warning.
        with open(path) as f:
            text = f.read()
        metres = os.path.join(self.tmp, "box_m.obj")
        with open(metres, "w") as f:
            f.write(re.sub(r"\b(\d+)000\b", r"\1", text))
        r = run(["scene", "info", metres])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertNotIn("implausible", r.stderr)

    def test_HarnessFlags(self):
        scripts = os.path.join(SOURCE, "scripts")
        cases = [
            (["run_benchmark", "tiny", "--seeds", "one"], "--seeds"),
            (["run_benchmark", "tiny", "--height-noise", "abc"], "--height-noise"),
            (["run_benchmark", "tiny", "--height-noise", "nan"], "--height-noise"),
            (["run_benchmark", "tiny", "--seeds", "-1"], "--seeds"),
            (["run_benchmark", "tiny", "--views", "-5"], "--views"),
            (["run_benchmark", "tiny", "--max-altitude", "inf"], "--max-altitude"),
            (["run_benchmark", "tiny", "--jobs", "0"], "--jobs"),
            (["ablate", "height-noise", "tiny", "--seeds", "one"], "--seeds"),
            (["ablate", "height-noise", "tiny", "--noise-levels", "abc"], "--noise-levels"),
            (["nightly", "--tolerance", "nan"], "--tolerance"),
            (["nightly", "--jobs", "-1"], "--jobs"),
        ]
        for argv, flag in cases:
            with self.subTest(argv=argv):
                r = subprocess.run([os.path.join(scripts, argv[0])] + argv[1:] + ["--no-setup"],
                                   capture_output=True, text=True, cwd=self.tmp, timeout=120)
                self.assertEqual(r.returncode, 2, r.stderr)
                self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
                self.assertIn("argument %s:" % flag, r.stderr)
                self.assertNotIn("Traceback", r.stderr)

    def test_SatelliteWorldFile(self):
        sat = os.path.join(self.tmp, "sat")
        r = run(["satellite", "tiny", "--out", sat])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(sat, "satellite.prj")) as f:
            self.assertTrue(f.read().startswith("PROJCS["))
        common = ["heights", "--footprints", os.path.join(sat, "footprints.geojson"),
                  "--image", os.path.join(sat, "satellite.png"),
                  "--sun-azimuth-deg", "135", "--sun-elevation-deg", "45"]
        heights = {}
        for name, georef in (("georef", ["--georef", os.path.join(sat, "georef.json")]),
                             ("world", ["--world-file", os.path.join(sat, "satellite.pgw")])):
            out = os.path.join(self.tmp, name)
            r = run(common + georef + ["--out", out])
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(os.path.join(out, "heights.json")) as f:
                heights[name] = [b.get("height_m") for b in json.load(f)["buildings"]]
        self.assertEqual(heights["world"], heights["georef"])
        self.assertTrue(all(h and h > 2 for h in heights["world"]), heights)
        # Without the .prj the footprints' CRS is assumed, with a warning that says so.
        lone = os.path.join(self.tmp, "lone.pgw")
        shutil.copy(os.path.join(sat, "satellite.pgw"), lone)
        r = run(common + ["--world-file", lone, "--out", os.path.join(self.tmp, "lone")])
        self.assertIn("has no %s beside it" % os.path.join(self.tmp, "lone.prj"), r.stderr)

    def test_ProxyFormats(self):
        data = os.path.join(os.environ.get("OFFSITE_SOURCE_DIR", ""), "data", "kawasaki-footprints")
        proxies = {}
        for name in ("bd_demo.json", "bd_demo.gpkg"):
            out = os.path.join(self.tmp, name)
            r = run(["proxy", "--footprints", os.path.join(data, name), "--out", out])
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertEqual(json.loads(r.stdout)["buildings"], 1374)
            with open(os.path.join(out, "proxy.json")) as f:
                proxies[name] = json.load(f)
            proxies[name].pop("source")
        self.assertEqual(proxies["bd_demo.gpkg"], proxies["bd_demo.json"])
        bad = os.path.join(self.tmp, "broken.gpkg")
        with open(bad, "w") as f:
            f.write("not a GeoPackage\n")
        out = os.path.join(self.tmp, "bad")
        r = run(["proxy", "--footprints", bad, "--out", out])
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("error: %s: " % bad, r.stderr)
        self.assertFalse(os.path.exists(out))


if __name__ == "__main__":
    unittest.main()
