#!/usr/bin/python3
"""What rviz shows: scripts/rviz_screenshot.sh renders rviz/helix_rod.rviz under Xvfb against helix_rod_node
with a fixed load, and the screenshot must show the tube where the rod is and nowhere else.

The rod's place on the screen is computed, not assumed: the reference node of test_rviz_tube.test (same load,
same parameters, no tube, no tf) gives the centerline, and the Orbit view of the .rviz file projects it into the
3D view found in the screenshot (its background is (48, 48, 48)). The tube's colour is recognised by hue and
saturation (shading changes its brightness only).

1. Tube on: pixels of the tube's hue cover a good part of the projected tube, every piece of the rod along its
   length, and none lies outside the rod's bounding region (the projected tube's box plus a margin).
2. Tube off (publish_tube:=false, otherwise the same): no pixel of the tube's hue anywhere in the 3D view, while
   the blue centerline is drawn where the projection puts it (so rviz did render the scene).

Private parameters: ~publish_tube (default true; false must make test 1 fail), ~force, ~torque, ~tube_color,
~diameter, ~reference (the reference node's name), ~attempts (screenshots tried for test 1, default 2).
Images are kept in $HELIX_ROD_RVIZ_OUT if set, else in a temporary folder that is removed when all passed.
"""
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import rospkg
import rospy
import rostest
from nav_msgs.msg import Path

PKG = "helix_rod"
PKG_DIR = rospkg.RosPack().get_path(PKG)
sys.path.insert(0, os.path.join(PKG_DIR, "scripts"))
import rviz_image as ri  # noqa: E402

RVIZ_CONFIG = os.path.join(PKG_DIR, "rviz", "helix_rod.rviz")
SCRIPT = os.path.join(PKG_DIR, "scripts", "rviz_screenshot.sh")
CENTERLINE_BLUE = (25, 120, 255)  # the Path display's colour in rviz/helix_rod.rviz

EDGE = 3.0          # px: the projected tube's edge is this exact (measured error below 2 px)
MARGIN = 15         # px: the rod's bounding region is the projected tube's box grown by this
MIN_COVER = 0.6     # the tube's hue must cover this fraction of the projected tube, and at most MAX_COVER of it
MAX_COVER = 1.5     # (1.04 measured: the TF axes and frame names hide a little, the outline rounds up)
PIECES = 6          # the rod in this many pieces along its length ...
MIN_PIECE = 0.4     # ... each covered at least this much (0.97 to 1.19 measured)
MAX_NEAR = 0.05     # tube-hue pixels in the margin but off the projected tube, as a fraction of those on it


def seg_dist(p, a, b):
    """Distance from p to the segment ab, and the parameter t in [0, 1] of the nearest point."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    ll = dx * dx + dy * dy
    t = 0.0 if ll == 0.0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / ll))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy), t


class ProjectedRod:
    """The tube's outline on the screen: the projected centerline with the projected radius at each sample."""

    def __init__(self, points, diameter, cam, box):
        self.q = [cam.project(p, box) for p in points]
        if any(q is None for q in self.q):
            raise AssertionError("part of the rod is behind the camera of %s" % RVIZ_CONFIG)
        self.r = [cam.pixels_per_metre(p, box) * diameter / 2.0 for p in points]
        segs = range(len(self.q) - 1)
        self.seg_len = [math.dist(self.q[i], self.q[i + 1]) for i in segs]
        self.length = sum(self.seg_len)
        # projected area of the tube (a band of the projected diameter along the projected centerline)
        self.area = sum(self.seg_len[i] * (self.r[i] + self.r[i + 1]) for i in segs)
        rmax = max(self.r)
        xs = [q[0] for q in self.q]
        ys = [q[1] for q in self.q]
        self.region = (int(min(xs) - rmax) - MARGIN, int(min(ys) - rmax) - MARGIN,
                       int(math.ceil(max(xs) + rmax)) + MARGIN, int(math.ceil(max(ys) + rmax)) + MARGIN)

    def nearest(self, p):
        """(distance from the tube's projected outline, negative inside; arc-length fraction of the nearest point)."""
        best, where, s = float("inf"), 0.0, 0.0
        for i in range(len(self.q) - 1):
            d, t = seg_dist(p, self.q[i], self.q[i + 1])
            d -= self.r[i] + t * (self.r[i + 1] - self.r[i])
            if d < best:
                best, where = d, (s + t * self.seg_len[i]) / max(self.length, 1e-9)
            s += self.seg_len[i]
        return best, where

    def piece_areas(self, n):
        """Projected tube area of each of n equal pieces of the projected length."""
        areas = [0.0] * n
        s = 0.0
        for i in range(len(self.q) - 1):
            steps = max(1, int(self.seg_len[i]))
            for k in range(steps):
                t = (k + 0.5) / steps
                frac = (s + t * self.seg_len[i]) / max(self.length, 1e-9)
                rr = self.r[i] + t * (self.r[i + 1] - self.r[i])
                areas[min(n - 1, int(frac * n))] += 2.0 * rr * self.seg_len[i] / steps
            s += self.seg_len[i]
        return areas


def report(msg):
    """To the test's log and stderr (rostest keeps the latter in the test's output)."""
    rospy.loginfo("test_rviz_tube: %s", msg)
    print("test_rviz_tube: " + msg, file=sys.stderr, flush=True)


def inside(p, box):
    return box[0] <= p[0] < box[2] and box[1] <= p[1] < box[3]


class TestRvizTube(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_rviz_tube", anonymous=True)
        cls.publish_tube = bool(rospy.get_param("~publish_tube", True))
        cls.force = [float(x) for x in rospy.get_param("~force", [0.0, 0.0, -200.0])]
        cls.torque = [float(x) for x in rospy.get_param("~torque", [6.0, 0.0, 0.0])]
        color = [float(x) for x in rospy.get_param("~tube_color", [1.0, 0.45, 0.0, 1.0])]
        cls.hue = ri.hue_of(color[:3])
        cls.diameter = float(rospy.get_param("~diameter", 0.005))
        cls.attempts = int(rospy.get_param("~attempts", 2))
        ref = rospy.get_param("~reference", "/helix_rod_ref")
        path = rospy.wait_for_message(ref + "/centerline", Path, timeout=60.0)
        cls.frame = path.header.frame_id
        cls.points = [(p.pose.position.x, p.pose.position.y, p.pose.position.z) for p in path.poses]
        cls.cam = ri.OrbitCamera.from_rviz(RVIZ_CONFIG)
        out = os.environ.get("HELIX_ROD_RVIZ_OUT", "")
        cls.keep = bool(out)
        if out:
            os.makedirs(out, exist_ok=True)
            cls.out = out
        else:
            cls.out = tempfile.mkdtemp(prefix="helix_rod_rviz_")
        cls.failed = False

    @classmethod
    def tearDownClass(cls):
        if cls.keep or cls.failed:
            print("rviz screenshots in %s" % cls.out)
        else:
            shutil.rmtree(cls.out, ignore_errors=True)

    def run(self, result=None):  # remember a failure so the images are kept
        result = super().run(result)
        if result is not None and (result.failures or result.errors):
            type(self).failed = True
        return result

    def screenshot(self, name, publish_tube):
        png = os.path.join(self.out, name + ".png")
        vec = lambda v: "[%s]" % ", ".join(repr(float(x)) for x in v)  # noqa: E731
        cmd = ["bash", SCRIPT, "--timeout", "150", "--settle", "2", "--keep-logs", os.path.join(self.out, name + "_logs"),
               png, "initial_force:=" + vec(self.force), "initial_torque:=" + vec(self.torque),
               "publish_tube:=" + ("true" if publish_tube else "false")]
        rospy.loginfo("test_rviz_tube: %s", " ".join(cmd))
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            output, _ = proc.communicate(timeout=240)
        except subprocess.TimeoutExpired:
            proc.terminate()  # the script stops what it started on SIGTERM
            try:
                output, _ = proc.communicate(timeout=60)
            except subprocess.TimeoutExpired:
                proc.kill()
                output, _ = proc.communicate()
            self.fail("rviz_screenshot.sh took more than 240 s:\n" + output)
        self.assertEqual(proc.returncode, 0, "rviz_screenshot.sh failed:\n" + output)
        img = ri.load(png)
        box = ri.render_area(img)
        self.assertGreater(box[2] - box[0], 300, "3D view not found in %s: %s" % (png, box))
        self.assertGreater(box[3] - box[1], 300, "3D view not found in %s: %s" % (png, box))
        return png, img, box

    def measure(self, img, box):
        rod = ProjectedRod(self.points, self.diameter, self.cam, box)
        on, near, out = 0, 0, 0
        piece = [0] * PIECES
        raw = ri.hue_pixels(img, box, self.hue)
        pixels = ri.solid(raw)
        for p in pixels:
            if not inside(p, rod.region):
                out += 1
                continue
            d, frac = rod.nearest((p[0] + 0.5, p[1] + 0.5))
            if d <= EDGE:
                on += 1
                piece[min(PIECES - 1, int(frac * PIECES))] += 1
            else:
                near += 1
        areas = rod.piece_areas(PIECES)
        return dict(rod=rod, raw=len(raw), on=on, near=near, out=out, cover=on / max(rod.area, 1.0),
                    pieces=[piece[i] / max(areas[i], 1.0) for i in range(PIECES)])

    def check_tube(self, m):
        """The failures of check 1 (an empty list when the tube is drawn where the rod is and nowhere else)."""
        bad = []
        if not MIN_COVER <= m["cover"] <= MAX_COVER:
            bad.append("the tube's hue covers %.2f of the projected tube (%d of %.0f px), want %.2f to %.2f"
                       % (m["cover"], m["on"], m["rod"].area, MIN_COVER, MAX_COVER))
        thin = [i for i, c in enumerate(m["pieces"]) if c < MIN_PIECE]
        if thin:
            bad.append("pieces %s of %d along the rod are (almost) not drawn: cover %s"
                       % (thin, PIECES, ["%.2f" % c for c in m["pieces"]]))
        if m["out"] > 0:
            bad.append("%d pixels of the tube's hue outside the rod's region %s" % (m["out"], m["rod"].region))
        if m["near"] > MAX_NEAR * max(m["on"], 1):
            bad.append("%d pixels of the tube's hue off the projected tube (%d on it)" % (m["near"], m["on"]))
        return bad

    def test_1_tube_where_the_rod_is(self):
        self.assertEqual(self.frame, "rod_base", "the view's fixed frame is rod_base")
        self.assertGreaterEqual(len(self.points), 2)
        for k in range(max(1, self.attempts)):
            png, img, box = self.screenshot("tube_%d" % k, self.publish_tube)
            m = self.measure(img, box)
            bad = self.check_tube(m)
            report("%s: 3D view %s, rod region %s, projected tube %.0f px; tube-hue pixels: %d (%d not isolated): "
                   "%d on the tube (cover %.2f, pieces %s), %d near it, %d outside the region"
                   % (png, box, m["rod"].region, m["rod"].area, m["raw"], m["on"] + m["near"] + m["out"], m["on"],
                      m["cover"], " ".join("%.2f" % c for c in m["pieces"]), m["near"], m["out"]))
            if not bad:
                return
            rospy.logwarn("test_rviz_tube: attempt %d: %s", k + 1, "; ".join(bad))
        self.fail("; ".join(bad) + " (in %s)" % png)

    def test_2_nothing_without_the_tube(self):
        png, img, box = self.screenshot("no_tube", False)
        m = self.measure(img, box)
        rod = m["rod"]
        blue = ri.hue_pixels(img, box, ri.hue_of([c / 255.0 for c in CENTERLINE_BLUE]), hue_tol=8.0)
        on_line = sum(1 for p in blue if rod.nearest((p[0] + 0.5, p[1] + 0.5))[0] <= EDGE)
        report("%s: 3D view %s; tube-hue pixels: %d (%d not isolated) in the view; centerline-blue pixels: %d on "
               "the projected rod (projected length %.0f px)"
               % (png, box, m["raw"], m["on"] + m["near"] + m["out"], on_line, rod.length))
        self.assertGreaterEqual(on_line, 0.5 * rod.length,
                                "the centerline is not drawn where the projection puts it: rviz did not render the "
                                "scene, or the projection is wrong (%s)" % png)
        self.assertEqual(m["on"] + m["near"] + m["out"], 0,
                         "pixels of the tube's hue (not isolated) with publish_tube false (%s)" % png)


if __name__ == "__main__":
    rostest.rosrun(PKG, "test_rviz_tube", TestRvizTube, sys.argv)
