#!/usr/bin/env python3
"""Plays a load sweep on the rod in the manner of the paper's Fig. 4: the force rises, the helix tightens.

Publishes geometry_msgs/WrenchStamped on `wrench` (remap it to the node's ~wrench) and prints each solved
configuration received on `configuration`.

Private parameters (SI units):
  ~force_start, ~force_end  [N]    axial force magnitude, swept geometrically (default 0.5 -> 47.5)
  ~force_direction          [-]    3 values, direction of the force in ~frame (default [0, 0, 1])
  ~torque                   [N m]  3 values, constant torque on the tip about the tip point
  ~steps                    [-]    number of loads in one sweep (default 60)
  ~rate                     [Hz]   loads per second (default 10)
  ~loops                    [-]    sweeps to play (0: forever; default 1)
  ~bounce                   [-]    alternate the sweep direction each loop (up, down, up, ...), so a followed
                                   branch is retraced instead of jumping back to the start (default false)
  ~frame                    [-]    frame_id of the wrench (default "" = the node's base frame)
  ~print                    [-]    print each configuration (default true)
"""
import math
import sys

import rospy
from geometry_msgs.msg import WrenchStamped
from helix_rod.msg import RodConfiguration

STATUS = {0: "OK", 1: "STRAIGHT", 2: "NO_EQUILIBRIUM", 3: "INVALID_INPUT", 4: "PURE_COUPLE", 5: "GENERAL"}


def on_config(c):
    if not rospy.get_param("~print", True):
        return
    print("F=%8.4f N  status=%-8s R=%.6g m  theta=%.4f rad  helix_angle=%.4f rad  turns=%.3f  pitch=%.6g m  "
          "%s %s  branch %d/%d  residual=%.1e  solve=%.1f us" % (
              c.axial_force, STATUS.get(c.status, str(c.status)), c.radius, c.theta, c.helix_angle, c.turns,
              c.pitch, "tension" if c.tension else "compression",
              {1: "right", -1: "left", 0: "-"}[c.handedness], c.branch_index + 1, c.branch_count,
              c.residual, c.solve_time * 1e6) +
          ("  SELF-CONTACT" if c.self_contact else "") + ("  BRANCH LOST AT FOLD" if c.branch_lost else ""),
          flush=True)


def main():
    rospy.init_node("load_sweep")
    f0 = float(rospy.get_param("~force_start", 0.5))
    f1 = float(rospy.get_param("~force_end", 47.5))
    d = [float(x) for x in rospy.get_param("~force_direction", [0.0, 0.0, 1.0])]
    tq = [float(x) for x in rospy.get_param("~torque", [0.0, 0.0, 0.0])]
    steps = int(rospy.get_param("~steps", 60))
    rate = float(rospy.get_param("~rate", 10.0))
    loops = int(rospy.get_param("~loops", 1))
    frame = rospy.get_param("~frame", "")
    bounce = bool(rospy.get_param("~bounce", False))
    n = math.sqrt(sum(x * x for x in d))
    if not (f0 > 0 and f1 > 0 and steps >= 2 and rate > 0 and n > 0 and len(tq) == 3):
        rospy.logfatal("load_sweep: need force_start, force_end > 0, steps >= 2, rate > 0, a force direction "
                       "and 3 torque values")
        return 2
    d = [x / n for x in d]
    pub = rospy.Publisher("wrench", WrenchStamped, queue_size=10)
    rospy.Subscriber("configuration", RodConfiguration, on_config, queue_size=100)
    t0 = rospy.get_time()
    while pub.get_num_connections() == 0 and not rospy.is_shutdown() and rospy.get_time() - t0 < 10.0:
        rospy.sleep(0.05)
    r = rospy.Rate(rate)
    k = 0
    while not rospy.is_shutdown() and (loops == 0 or k < loops):
        for i in range(steps):
            if rospy.is_shutdown():
                break
            x = i / (steps - 1.0)
            if bounce and k % 2 == 1:
                x = 1.0 - x
            f = f0 * (f1 / f0) ** x
            w = WrenchStamped()
            w.header.stamp = rospy.Time.now()
            w.header.frame_id = frame
            w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (f * x for x in d)
            w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = tq
            pub.publish(w)
            r.sleep()
        k += 1
    rospy.sleep(0.5)
    return 0


if __name__ == "__main__":
    sys.exit(main())
