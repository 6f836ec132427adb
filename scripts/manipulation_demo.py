#!/usr/bin/python3
"""The manipulation demo's gripper (launch/manipulation_demo.launch): a rod held between a fixed base and a gripper
that this script moves in tf; helix_rod_node follows the gripper (~grip_frame) and answers "what if" questions.

1. start: the gripper carries the rod from straight (tip at (L, 0, 0) of the base, the base's orientation) to the
   start pose (~start, the base's orientation) along an approach that picks the branch without a snap: ~via_steps
   straight steps to ~via, then ~start_steps straight steps to ~start. The node follows the gripper in tf; every
   configuration it publishes on the way is checked (its tip on the gripper's pose, stable, no snap).
2. preview: ~preview_tip_path of the straight gripper motion from the start pose to the goal pose (~goal turned by
   ~goal_rotation; position and orientation interpolated, ~steps poses) from the node's held equilibrium, published
   on the node's ~preview (red rods and a mark where it snaps). It must snap, releasing more than ~min_snap_energy:
   else the demo has nothing to show and fails (exit 1). It is not done.
3. plan: ~plan_tip_path to the goal pose from the node's held equilibrium: a gripper path that never snaps (the
   green rods on ~planned_rods), previewed safe by ~preview_tip_path.
4. following: the gripper follows the plan in tf, pose by pose (exactly the poses previewed: a step cut into finer
   steps is a different path for the rod), and the rod follows the gripper: every configuration the node publishes
   is checked (its tip on the gripper's pose, stable, no snap).
5. goal: the rod rests in the planned goal equilibrium (its base force within 1e-6 of the plan's).
With ~loops 0 (rviz) it goes back along the reversed plan, previewed safe too, and again from stage 2.

The default start, (0.6, 0.3, 0.1) L reached via (0.8, -0.1, -0.2) L in 10 + 20 steps, holds the rod in its
least-energy stable shape with m(0).z < -A/L (test/node/test_preview_tip_path.cpp and test/core/
test_manipulation_preview.cpp take the same one; the straight approach would end in its other shape of equal energy).
Its gripper turned about z by -1.5 rad (the default goal) in 40 steps snaps at pose 7 of 40, releasing about
0.19 J, while the planner finds a path that does not snap.

The gripper's own frame is not the rod's material frame: its z axis points along the rod out of the tip (a
common tool-frame convention), and a static transform (~grip_frame_adapter in the launch file, as the README shows)
gives the frame the node follows, whose x axis is the tangent out of the rod's end. This script broadcasts
~world -> ~gripper so that the adapted frame is at the wanted tip pose: gripper = wanted * adapter^-1.

Private parameters (SI units; positions in units of L, in the base frame):
  ~node [-] the rod's node ("helix_rod");  ~world [-] the fixed frame ("world");  ~gripper [-] the gripper's frame
  ("gripper");  ~adapter_rpy [rad] gripper -> grip_frame rotation ([0, -pi/2, 0]);
  ~start [L] the start tip position, the base's orientation ([0.6, 0.3, 0.1]);  ~via [L] the approach's waypoint
  ([0.8, -0.1, -0.2]);  ~via_steps [-] straight steps from the straight rod to ~via (10; 0: no waypoint);
  ~start_steps [-] straight steps from there to ~start (20);
  ~goal [L] the goal tip position (empty: ~start);  ~goal_rotation [rad] rotation vector of the goal's frame
  ([0, 0, -1.5]);  ~steps [-] poses of the straight preview (40);  ~min_snap_energy [J] the preview's snap must
  release more (1e-3);
  ~rate [Hz] gripper steps a second (10);  ~hold [s] pause after each stage (0);  ~loops [-] 0: forever (back and
  forth), else that many (1);  ~timeout [s] wait for one answer (10);  ~print [-] print every step (false);
  ~stop_after [-] a stage name (start, preview, plan, following, goal): stay there, the gripper held, until shut
  down (scripts/manipulation_strip.sh takes its pictures so; "": run on).
Each stage prints a line "[stage] <name>: ..." .
Exit status: 0 when every stage did what it says; 1 when one did not (the approach snapped or was not stable, the
preview failed or did not snap, no plan, the plan is not safe, the rod did not follow); 2 on invalid parameters
(among them a start, via or goal at or beyond the rod's reach).
"""
import math
import sys
import threading

import rospy
import tf2_ros
from geometry_msgs.msg import PoseStamped, TransformStamped
from helix_rod.msg import RodConfiguration
from helix_rod.srv import PlanTipPath, PlanTipPathRequest, PreviewTipPath, PreviewTipPathRequest
from nav_msgs.msg import Path
from visualization_msgs.msg import Marker, MarkerArray

STATUS = {0: "OK", 1: "STRAIGHT", 2: "NO_EQUILIBRIUM", 3: "INVALID_INPUT", 4: "PURE_COUPLE", 5: "GENERAL"}


class Failed(Exception):
    pass


class BadParameter(Exception):
    pass


class Stopped(Exception):
    """Raised after ~stop_after's stage once the node is shut down."""


# --- quaternions (x, y, z, w) -------------------------------------------------------------------------------------
def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def qconj(q):
    return (-q[0], -q[1], -q[2], q[3])


def qrot(q, v):
    x, y, z, _ = qmul(qmul(q, (v[0], v[1], v[2], 0.0)), qconj(q))
    return (x, y, z)


def from_rotation_vector(r):
    a = math.sqrt(sum(c * c for c in r))
    if a < 1e-15:
        return (0.0, 0.0, 0.0, 1.0)
    s = math.sin(0.5 * a) / a
    return (r[0] * s, r[1] * s, r[2] * s, math.cos(0.5 * a))


def from_rpy(roll, pitch, yaw):
    return qmul(from_rotation_vector((0, 0, yaw)), qmul(from_rotation_vector((0, pitch, 0)),
                                                        from_rotation_vector((roll, 0, 0))))


def slerp(a, b, t):
    d = sum(x * y for x, y in zip(a, b))
    if d < 0:
        b, d = tuple(-x for x in b), -d
    if d > 0.9999995:
        q = tuple(x + t * (y - x) for x, y in zip(a, b))
    else:
        th = math.acos(d)
        q = tuple((math.sin((1 - t) * th) * x + math.sin(t * th) * y) / math.sin(th) for x, y in zip(a, b))
    n = math.sqrt(sum(x * x for x in q))
    return tuple(x / n for x in q)


def angle(a, b):
    d = abs(sum(x * y for x, y in zip(a, b)))
    return 2.0 * math.acos(min(1.0, d))


class Pose:
    def __init__(self, p, q):
        self.p, self.q = tuple(p), tuple(q)

    def compose(self, other):
        r = qrot(self.q, other.p)
        return Pose((self.p[0] + r[0], self.p[1] + r[1], self.p[2] + r[2]), qmul(self.q, other.q))

    def inverse(self):
        qi = qconj(self.q)
        r = qrot(qi, self.p)
        return Pose((-r[0], -r[1], -r[2]), qi)

    def lerp(self, other, t):
        return Pose(tuple(a + t * (b - a) for a, b in zip(self.p, other.p)), slerp(self.q, other.q, t))

    def msg(self, frame):
        m = PoseStamped()
        m.header.frame_id = frame
        (m.pose.position.x, m.pose.position.y, m.pose.position.z) = self.p
        (m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w) = self.q
        return m

    @staticmethod
    def of(m):
        return Pose((m.position.x, m.position.y, m.position.z),
                    (m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w))


def say(line):
    sys.stdout.write(line + "\n")
    sys.stdout.flush()


class Gripper:
    """Broadcasts world -> gripper so that the adapted frame (the node's grip_frame) is at a wanted tip pose
    (in the base frame), again and again at 20 Hz with the current time, as a robot's tf would."""

    def __init__(self, world, gripper, base_in_world, adapter):
        self.world, self.gripper = world, gripper
        self.base_in_world, self.adapter_inv = base_in_world, adapter.inverse()
        self.br = tf2_ros.TransformBroadcaster()
        self.lock = threading.Lock()
        self.tip = None
        self.timer = rospy.Timer(rospy.Duration(0.05), lambda _e: self.send())

    def move(self, tip):
        with self.lock:
            self.tip = tip
        self.send()

    def send(self):
        with self.lock:
            tip = self.tip
        if tip is None or rospy.is_shutdown():
            return
        g = self.base_in_world.compose(tip).compose(self.adapter_inv)
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id, t.child_frame_id = self.world, self.gripper
        (t.transform.translation.x, t.transform.translation.y, t.transform.translation.z) = g.p
        (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w) = g.q
        try:
            self.br.sendTransform(t)
        except rospy.ROSException:
            pass  # shutting down


class Answers:
    """The node's configurations; wait() for the first one (after a given count) whose tip holds a pose."""

    def __init__(self, node):
        self.cond = threading.Condition()
        self.configs = []
        rospy.Subscriber(node + "/configuration", RodConfiguration, self.add, queue_size=200)

    def add(self, c):
        with self.cond:
            self.configs.append(c)
            self.cond.notify_all()

    def count(self):
        with self.cond:
            return len(self.configs)

    def wait(self, tip, L, since, timeout):
        end = rospy.get_time() + timeout
        with self.cond:
            while not rospy.is_shutdown():
                for c in self.configs[since:]:
                    p = Pose.of(c.tip_pose)
                    if math.dist(p.p, tip.p) <= 1e-7 * L and angle(p.q, tip.q) <= 1e-7:
                        return c
                left = end - rospy.get_time()
                if left <= 0:
                    return None
                self.cond.wait(min(left, 0.05))
        return None


class Demo:
    def __init__(self):
        self.node = rospy.resolve_name(rospy.get_param("~node", "helix_rod"))
        try:
            self.L = float(rospy.get_param(self.node + "/length"))
            self.base = str(rospy.get_param(self.node + "/base_frame", "rod_base"))
        except KeyError:
            raise BadParameter("%s/length is not set (is the node running with its parameters?)" % self.node)
        self.world = str(rospy.get_param("~world", "world"))
        self.gripper_frame = str(rospy.get_param("~gripper", "gripper"))
        rpy = [float(x) for x in rospy.get_param("~adapter_rpy", [0.0, -math.pi / 2, 0.0])]
        start = [float(x) for x in rospy.get_param("~start", [0.6, 0.3, 0.1])]
        via = [float(x) for x in rospy.get_param("~via", [0.8, -0.1, -0.2])]
        self.via_steps = int(rospy.get_param("~via_steps", 10))
        self.start_steps = int(rospy.get_param("~start_steps", 20))
        goal = rospy.get_param("~goal", [])
        goal = [float(x) for x in goal] if goal not in ("", None) and len(goal) > 0 else list(start)
        rot = [float(x) for x in rospy.get_param("~goal_rotation", [0.0, 0.0, -1.5])]
        self.steps = int(rospy.get_param("~steps", 40))
        self.min_snap_energy = float(rospy.get_param("~min_snap_energy", 1e-3))
        self.rate = float(rospy.get_param("~rate", 10.0))
        self.hold = float(rospy.get_param("~hold", 0.0))
        self.loops = int(rospy.get_param("~loops", 1))
        self.timeout = float(rospy.get_param("~timeout", 10.0))
        self.printing = bool(rospy.get_param("~print", False))
        self.stop_after = str(rospy.get_param("~stop_after", ""))
        try:
            E = float(rospy.get_param(self.node + "/youngs_modulus"))
            d = float(rospy.get_param(self.node + "/diameter"))
            self.A = E * math.pi * d ** 4 / 64.0
        except (KeyError, ValueError, TypeError):
            self.A = 0.0  # not reported
        if self.stop_after not in ("", "start", "preview", "plan", "following", "goal"):
            raise BadParameter("~stop_after: start, preview, plan, following, goal or empty")
        if len(rpy) != 3 or len(start) != 3 or len(via) != 3 or len(goal) != 3 or len(rot) != 3:
            raise BadParameter("~adapter_rpy, ~start, ~via, ~goal and ~goal_rotation need 3 values each")
        if not (self.L > 0 and self.steps >= 1 and self.via_steps >= 0 and self.start_steps >= 1 and self.rate > 0
                and self.hold >= 0 and self.loops >= 0 and self.timeout > 0 and self.min_snap_energy >= 0):
            raise BadParameter("need steps >= 1, via_steps >= 0, start_steps >= 1, rate > 0, hold >= 0, loops >= 0, "
                               "timeout > 0, min_snap_energy >= 0")
        for name, p in (("goal", goal), ("start", start), ("via", via)):
            if not math.sqrt(sum(g * g for g in p)) < 1.0:
                raise BadParameter("the %s must lie within the rod's reach (|%s| < 1 L)" % (name, name))
        self.adapter = Pose((0, 0, 0), from_rpy(*rpy))
        self.straight = Pose((self.L, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
        self.start = Pose(tuple(self.L * g for g in start), (0.0, 0.0, 0.0, 1.0))
        self.via = Pose(tuple(self.L * g for g in via), (0.0, 0.0, 0.0, 1.0))
        self.goal = Pose(tuple(self.L * g for g in goal), from_rotation_vector(rot))

    def setup(self):
        buf = tf2_ros.Buffer()
        tf2_ros.TransformListener(buf)
        try:
            t = buf.lookup_transform(self.world, self.base, rospy.Time(0), rospy.Duration(self.timeout))
        except tf2_ros.TransformException as e:
            raise Failed("the base frame %s is not in tf under %s: %s" % (self.base, self.world, e))
        tr, r = t.transform.translation, t.transform.rotation
        self.gripper = Gripper(self.world, self.gripper_frame, Pose((tr.x, tr.y, tr.z), (r.x, r.y, r.z, r.w)),
                               self.adapter)
        self.answers = Answers(self.node)
        for srv in ("preview_tip_path", "plan_tip_path"):
            rospy.wait_for_service(self.node + "/" + srv, timeout=self.timeout)
        self.preview = rospy.ServiceProxy(self.node + "/preview_tip_path", PreviewTipPath)
        self.snap_pub = rospy.Publisher("~snap", MarkerArray, queue_size=1, latch=True)
        self.plan = rospy.ServiceProxy(self.node + "/plan_tip_path", PlanTipPath)

    def go(self, tip, what, allow_snap=False):
        """Moves the gripper to @p tip and waits until the node holds the rod there; checks the answer (stable, no
        snap unless @p allow_snap)."""
        since = self.answers.count()
        self.gripper.move(tip)
        c = self.answers.wait(tip, self.L, since, self.timeout)
        if c is None:
            raise Failed("%s: the node did not hold the tip at the gripper's pose within %.1f s" % (what, self.timeout))
        if c.status in (2, 3) or (c.snapped and not allow_snap) or c.stability != RodConfiguration.STABLE and c.status != 1:
            raise Failed("%s: %s, %s%s: %s" % (what, STATUS.get(c.status, c.status), "snapped, " if c.snapped else "",
                                              "stability %d" % c.stability, c.message))
        return c

    def stage(self, text):
        say("[stage] " + text)
        if text.split(":", 1)[0] == self.stop_after:
            say("[stage] holding here (stop_after) until shut down")
            rospy.spin()
            raise Stopped()
        if self.hold > 0:
            rospy.sleep(self.hold)

    def previewed(self, poses, publish, what):
        req = PreviewTipPathRequest()
        req.path = Path()
        req.path.header.frame_id = self.base
        req.path.poses = [p.msg(self.base) for p in poses]
        req.min_margin = 1e-3
        req.publish = publish
        res = self.preview(req)
        if not res.success:
            raise Failed("%s: the preview failed: %s" % (what, res.message))
        return res

    def straight_preview(self, start):
        """Previews the straight gripper motion from @p start to the goal from the held equilibrium (published):
        it must snap, releasing more than ~min_snap_energy, else Failed."""
        poses = [start.lerp(self.goal, (i + 1.0) / self.steps) for i in range(self.steps)]
        res = self.previewed(poses, True, "the straight gripper motion")
        if not res.snap_indices:
            raise Failed("the straight gripper motion to the goal does not snap (%s), so the demo has nothing to "
                         "show" % ("it is safe" if res.safe else "not safe: " + res.reason))
        i = res.snap_indices[0]
        if not res.snap_same_pose[0]:
            raise Failed("the straight gripper motion jumps to another shape at pose %d of %d, but its energy is "
                         "known at the pose only, not at the fold's: not the well-separated snap to show" % (
                             i + 1, self.steps))
        if not res.energy_released[0] > self.min_snap_energy:
            raise Failed("the straight gripper motion snaps at pose %d of %d releasing only %.3g J (<= %.3g J): "
                         "not a well-separated snap" % (i + 1, self.steps, res.energy_released[0],
                                                         self.min_snap_energy))
        self.mark_snap(res.configurations[i], "snaps at pose %d of %d: %.3g J" % (i + 1, self.steps,
                                                                             res.energy_released[0]))
        self.stage("preview: the straight gripper motion snaps at pose %d of %d (path fraction %.3f), releasing "
                   "%.4g J; %d snaps in all; not done" % (i + 1, self.steps, (i + 1.0) / self.steps,
                                                          res.energy_released[0], len(res.snap_indices)))

    def mark_snap(self, c, text):
        """~snap (latched): a red sphere at the tip pose where the previewed motion snaps and a label, larger than
        the node's own mark on ~preview (which the gripper's axes hide when the tip only turns)."""
        arr = MarkerArray()
        for i, kind in enumerate((Marker.SPHERE, Marker.TEXT_VIEW_FACING)):
            m = Marker()
            m.header.frame_id, m.header.stamp = self.base, rospy.Time.now()
            m.ns, m.id, m.type, m.action = "snap", i, kind, Marker.ADD
            q = c.tip_pose.position
            m.pose.position.x, m.pose.position.y, m.pose.position.z = q.x, q.y, q.z
            m.pose.orientation.w = 1.0
            if kind == Marker.SPHERE:
                m.scale.x = m.scale.y = m.scale.z = 0.04 * self.L
            else:
                m.pose.position.z += 0.12 * self.L
                m.scale.z = 0.05 * self.L
                m.text = text
            m.color.r, m.color.g, m.color.b, m.color.a = 0.9, 0.1, 0.1, 0.9
            arr.markers.append(m)
        self.snap_pub.publish(arr)

    def approach(self):
        """Carries the rod from straight to the start pose (via ~via), every configuration checked."""
        poses = [self.straight]
        if self.via_steps > 0:
            poses += [self.straight.lerp(self.via, (i + 1.0) / self.via_steps) for i in range(self.via_steps)]
        poses += [poses[-1].lerp(self.start, (i + 1.0) / self.start_steps) for i in range(self.start_steps)]
        # The first step from the straight rod buckles it: pushed in, the straight rod has no stable neighbour but
        # the buckled shapes, and the node takes the stable one; where they are too near-neutral to tell apart (a
        # first step of ~1e-5 L) it may report that as a snap from the straight rod, which is allowed here
        # (test_preview_tip_path.cpp's approach is the same). Every pose after it is checked.
        first = self.go(poses[1], "the approach, step 1 (buckling the straight rod)", allow_snap=True)
        c, k = self.follow(poses[1:], "the approach", done=1)
        m = c.base_wrench.torque
        branch = (", m(0).z = %.3f A/L" % (m.z * self.L / self.A)) if self.A > 0 else ""
        self.stage("start: the gripper carried the rod from straight to the start (%.2f, %.2f, %.2f) L in %d steps "
                   "(the first buckles the straight rod%s, margin %.2g), every one after it stable without a snap; "
                   "the rod rests at margin %.3f, energy %.4g J%s" % (
                       self.start.p[0] / self.L, self.start.p[1] / self.L, self.start.p[2] / self.L, k,
                       ", reported as a snap" if first.snapped else "", first.stability_margin,
                       c.stability_margin, c.energy, branch))

    def planned(self, goal, what):
        req = PlanTipPathRequest()
        req.goal = goal.msg(self.base)
        req.min_margin = 1e-3
        req.timeout = 10.0
        res = self.plan(req)
        if not res.success:
            raise Failed("%s: no plan: %s: %s" % (what, res.failure, res.message))
        poses = [Pose.of(p.pose) for p in res.path.poses]
        check = self.previewed(poses, False, what)
        if not check.safe:
            raise Failed("%s: the plan is not previewed safe: %s" % (what, check.reason))
        return res, poses

    def follow(self, poses, what, done=0):
        """Moves the gripper along poses[1:] (@p done steps of @p what before poses[0], for the numbering)."""
        r = rospy.Rate(self.rate)
        c, k, n = None, done, done + len(poses) - 1
        for tip in poses[1:]:
            c = self.go(tip, "%s, step %d" % (what, k + 1))
            k += 1
            if self.printing:
                say("%s %3d/%d: tip (%6.1f, %6.1f, %6.1f) mm  |n| = %.4g N  margin %.3f  %s" % (
                    what, k, n, 1e3 * tip.p[0], 1e3 * tip.p[1], 1e3 * tip.p[2],
                    math.sqrt(c.base_wrench.force.x ** 2 + c.base_wrench.force.y ** 2 + c.base_wrench.force.z ** 2),
                    c.stability_margin, STATUS.get(c.status, c.status)))
            if k == n // 2 and what == "to the goal":
                self.stage("following: the gripper is half way along the plan (%d of %d steps), the rod follows, "
                           "stability margin %.3f" % (k, n, c.stability_margin))
            r.sleep()
        return c, k

    def run(self):
        self.setup()
        self.go(self.straight, "the straight rod")
        self.approach()
        loop = 0
        while not rospy.is_shutdown() and (self.loops == 0 or loop < self.loops):
            self.straight_preview(self.start)
            res, poses = self.planned(self.goal, "the plan to the goal")
            self.stage("plan: %s; %d gripper poses, goal equilibrium %d of %d, planning %.3f s, previewed safe" % (
                "direct chart segment" if res.direct else "OMPL search", len(poses), res.goal_index,
                len(res.goal_configurations), res.planning_time))
            c, k = self.follow(poses, "to the goal")
            want = res.configurations[-1].base_wrench
            got = c.base_wrench
            dn = math.dist((want.force.x, want.force.y, want.force.z), (got.force.x, got.force.y, got.force.z))
            self.stage("goal: the rod followed the gripper through %d steps without a snap and rests in the planned "
                       "goal equilibrium (|n| = %.4g N, base force within %.1e N of the plan's)" % (
                           k, math.sqrt(got.force.x ** 2 + got.force.y ** 2 + got.force.z ** 2), dn))
            if dn > 1e-6 * (1.0 + math.sqrt(want.force.x ** 2 + want.force.y ** 2 + want.force.z ** 2)):
                raise Failed("the rod did not end in the planned goal equilibrium")
            loop += 1
            if self.loops != 0 and loop >= self.loops:
                break
            back = list(reversed(poses))
            check = self.previewed(back, False, "the way back")
            if not check.safe:
                raise Failed("the reversed plan is not safe: %s" % check.reason)
            self.follow(back, "back")
            self.stage("back at the start")
        say("manipulation demo done: %d loops" % loop)


def main():
    rospy.init_node("manipulation_demo")
    try:
        demo = Demo()
    except (BadParameter, ValueError, TypeError) as e:
        rospy.logfatal("manipulation_demo: %s", e)
        return 2
    try:
        demo.run()
    except Stopped:
        return 0
    except (Failed, rospy.ROSException, rospy.ServiceException) as e:
        if rospy.is_shutdown():
            return 0
        rospy.logerr("manipulation_demo: %s", e)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
