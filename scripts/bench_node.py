#!/usr/bin/python3
"""Node-level load and performance of helix_rod_node; prints a table and writes docs/node_performance.md.

    source $HELIX_ROD_WS/devel/setup.bash
    /usr/bin/python3 scripts/bench_node.py [--repeats 3] [--out docs/node_performance.md]

It starts its own roscore (a free port) and helix_rod_node (rosrun, built-in defaults), then, per repeat:
  * latency wrench -> ~centerline at 100 Hz and 1 kHz: the Path header stamp is the wrench's stamp
    (rod_node.cpp: publishSolution), so latency = arrival time of the Path - stamp set when sending;
  * ~solve round trip (persistent client) idle and during a flood (a separate publisher process, as fast as
    it manages up to --flood-rate);
  * the node's CPU share (utime+stime from /proc/<pid>/stat over wall time) and VmRSS in each phase;
  * the node's CPU time per 1000 wrenches at 1 kHz with and without subscribers on ~centerline and ~markers
    (the node builds Path and tube only when someone listens).
Then one fresh node with ~publish_tf true and one with false: VmRSS growth and CPU share under a 12 s flood
(the node's own tf2 listener buffers the transforms it broadcasts per wrench).
Absolute times depend on the machine and on whatever else runs; the ratios carry the claims. Figures are the
median over repeats, with [min-max].
"""
import argparse
import os
import socket
import statistics
import subprocess
import sys
import threading
import time
import xmlrpc.client

HERE = os.path.dirname(os.path.abspath(__file__))
NODE = "/helix_rod"
COIL_MX = 0.04  # with 20 N: R = |M_perp|/|F| = 2 mm, about 3 turns of the 40 mm rod (a real tube, not a cylinder)


def free_port():
    s = socket.socket()
    s.bind(("localhost", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def quantile(v, q):
    if not v:
        return float("nan")
    v = sorted(v)
    return v[min(len(v) - 1, int(q * len(v)))]


def proc_cpu(pid):
    with open("/proc/%d/stat" % pid) as f:
        s = f.read()
    fields = s[s.rfind(")") + 2:].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def proc_rss_kb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return -1


def machine():
    cpu = "unknown"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    nproc = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip()
    with open("/proc/loadavg") as f:
        load = " ".join(f.read().split()[:3])
    return cpu, nproc, load


# --- flood child: a separate process so that its GIL does not slow the measuring client ----------------------
def flood_child(rate, duration):
    import rospy
    from geometry_msgs.msg import WrenchStamped
    rospy.init_node("bench_flood", anonymous=True, disable_signals=True)
    pub = rospy.Publisher(NODE + "/wrench", WrenchStamped, queue_size=100, tcp_nodelay=True)
    t_end = time.time() + 10
    while pub.get_num_connections() == 0 and time.time() < t_end:
        time.sleep(0.01)
    time.sleep(0.2)
    print("READY", flush=True)
    w = WrenchStamped()
    w.header.frame_id = "rod_base"
    w.wrench.torque.x = 6.0
    n = 0
    t0 = time.time()
    nxt = t0
    while True:
        now = time.time()
        if now - t0 >= duration:
            break
        due = int((now - t0) * rate) + 1
        while n < due:
            n += 1
            w.header.stamp = rospy.Time.now()
            w.wrench.force.z = 30.0 + 1e-5 * n
            pub.publish(w)
        nxt += 0.001
        d = nxt - time.time()
        if d > 0:
            time.sleep(d)
    el = time.time() - t0
    print("SENT %d %.6f %.9f" % (n, el, w.wrench.force.z), flush=True)
    time.sleep(0.5)


# --- the bench ------------------------------------------------------------------------------------------------
class Bench:
    def __init__(self, args):
        import rospy
        from geometry_msgs.msg import WrenchStamped
        from helix_rod.msg import RodConfiguration
        from helix_rod.srv import SolveRod, SolveRodRequest
        from nav_msgs.msg import Path
        from visualization_msgs.msg import MarkerArray
        self.rospy, self.WrenchStamped, self.Path, self.MarkerArray = rospy, WrenchStamped, Path, MarkerArray
        self.RodConfiguration, self.SolveRod, self.SolveRodRequest = RodConfiguration, SolveRod, SolveRodRequest
        self.args = args
        self.lock = threading.Lock()
        self.sent = {}
        self.lat = []
        self.configs = 0
        self.paths = 0
        rospy.init_node("bench_node", anonymous=True, disable_signals=True)
        self.pub = rospy.Publisher(NODE + "/wrench", WrenchStamped, queue_size=100, tcp_nodelay=True)
        self.cfg_sub = rospy.Subscriber(NODE + "/configuration", RodConfiguration, self.on_config, queue_size=1000,
                                        tcp_nodelay=True)
        self.n = 0
        self.pid = None
        self.connect()

    def connect(self):
        """(Re)connects to the node: service, wrench subscriber, pid (after a restart of the node)."""
        old = self.pid
        t_end = time.time() + 30
        while time.time() < t_end:
            try:
                pid = self.node_pid()
                if pid != old:
                    break
            except Exception:
                pass
            time.sleep(0.2)
        self.rospy.wait_for_service(NODE + "/solve", timeout=30)
        self.srv = self.rospy.ServiceProxy(NODE + "/solve", self.SolveRod, persistent=True)
        t_end = time.time() + 10
        while self.pub.get_num_connections() == 0 and time.time() < t_end:
            time.sleep(0.01)
        time.sleep(0.5)
        self.pid = self.node_pid()

    def node_pid(self):
        import rosgraph
        uri = rosgraph.Master(self.rospy.get_name()).lookupNode(NODE)
        code, _, pid = xmlrpc.client.ServerProxy(uri).getPid(self.rospy.get_name())
        assert code == 1, "getPid failed"
        return pid

    def on_config(self, m):
        with self.lock:
            self.configs += 1

    def on_path(self, m):
        t = time.time()
        with self.lock:
            self.paths += 1
            key = (m.header.stamp.secs, m.header.stamp.nsecs)
            if key in self.sent:
                self.lat.append(t - m.header.stamp.to_sec())

    def subscribe_drawings(self, path=True, markers=True):
        subs = []
        if path:
            subs.append(self.rospy.Subscriber(NODE + "/centerline", self.Path, self.on_path, queue_size=1000,
                                              tcp_nodelay=True))
        if markers:
            subs.append(self.rospy.Subscriber(NODE + "/markers", self.MarkerArray, lambda m: None, queue_size=10,
                                              tcp_nodelay=True))
        time.sleep(1.0)  # let the connections form (and the latched first messages arrive)
        return subs

    def publish_at(self, rate, duration, mx=6.0):
        """Publishes distinct wrenches (20 N along z, @mx N m about x) at @rate for @duration s."""
        w = self.WrenchStamped()
        w.header.frame_id = "rod_base"
        w.wrench.torque.x = mx
        t0 = time.time()
        k = 0
        while True:
            target = t0 + k / rate
            now = time.time()
            if target - t0 >= duration:
                break
            if target > now:
                time.sleep(target - now)
            self.n += 1
            w.header.stamp = self.rospy.Time.now()
            w.wrench.force.z = 20.0 + 1e-5 * (self.n % 100000)
            with self.lock:
                self.sent[(w.header.stamp.secs, w.header.stamp.nsecs)] = True
            self.pub.publish(w)
            k += 1
        return k, time.time() - t0

    def latency(self, rate, duration):
        subs = self.subscribe_drawings(path=True, markers=False)
        with self.lock:
            self.lat, self.sent, self.paths = [], {}, 0
        cpu0, t0 = proc_cpu(self.pid), time.time()
        n, el = self.publish_at(rate, duration)
        cpu1, t1 = proc_cpu(self.pid), time.time()
        time.sleep(0.5)
        for s in subs:
            s.unregister()
        with self.lock:
            lat = list(self.lat)
        time.sleep(0.5)
        return {"p50": quantile(lat, 0.5), "p99": quantile(lat, 0.99), "received": len(lat), "sent": n,
                "rate": n / el, "cpu_share": (cpu1 - cpu0) / (t1 - t0), "rss": proc_rss_kb(self.pid)}

    def rtts(self, n, gap=0.0, stop=None):
        req = self.SolveRodRequest()
        req.mode = req.WRENCH
        req.wrench.wrench.force.z = 20.0
        req.wrench.wrench.torque.x = 6.0
        out = []
        for _ in range(n):
            if stop is not None and stop.is_set():
                break
            t = time.perf_counter()
            r = self.srv(req)
            out.append(time.perf_counter() - t)
            assert r.success, r.message
            if gap:
                time.sleep(gap)
        return out

    def idle(self, duration):
        cpu0, t0 = proc_cpu(self.pid), time.time()
        time.sleep(duration)
        return {"cpu_share": (proc_cpu(self.pid) - cpu0) / (time.time() - t0), "rss": proc_rss_kb(self.pid)}

    def flood(self, duration):
        child = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--flood-child",
                                  str(self.args.flood_rate), str(duration)], stdout=subprocess.PIPE, text=True)
        assert child.stdout.readline().strip() == "READY"
        with self.lock:
            c0 = self.configs
        cpu0, t0 = proc_cpu(self.pid), time.time()
        stop = threading.Event()
        busy = []
        th = threading.Thread(target=lambda: busy.extend(self.rtts(100000, 0.002, stop)))
        th.start()
        line = child.stdout.readline().split()
        cpu1, t1 = proc_cpu(self.pid), time.time()
        stop.set()
        th.join()
        child.wait()
        time.sleep(0.5)
        with self.lock:
            processed = self.configs - c0
        sent, el = int(line[1]), float(line[2])
        return {"rate": sent / el, "sent": sent, "processed": processed, "cpu_share": (cpu1 - cpu0) / (t1 - t0),
                "rss": proc_rss_kb(self.pid), "rtt_p50": quantile(busy, 0.5), "rtt_p99": quantile(busy, 0.99),
                "rtt_n": len(busy)}

    def cpu_per_1000(self, with_subs, rate, duration, mx=6.0):
        subs = self.subscribe_drawings() if with_subs else []
        with self.lock:
            c0 = self.configs
        cpu0 = proc_cpu(self.pid)
        n, el = self.publish_at(rate, duration, mx)
        time.sleep(0.3)
        cpu1 = proc_cpu(self.pid)
        with self.lock:
            processed = self.configs - c0
        for s in subs:
            s.unregister()
        time.sleep(0.5)
        return {"ms_per_1000": 1e6 * (cpu1 - cpu0) / n, "processed": processed, "sent": n,
                "ms_per_1000_processed": 1e6 * (cpu1 - cpu0) / max(1, processed), "wall": el + 0.3}


NODE_LOG = "/tmp/bench_node_%d.log" % os.getpid()


def start_node(extra_args=()):
    log = open(NODE_LOG, "a")
    return subprocess.Popen(["rosrun", "helix_rod", "helix_rod_node", "__name:=helix_rod"] + list(extra_args),
                            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def check_alive(procs, what):
    rc = procs[1].poll()
    if rc is not None:
        raise RuntimeError("helix_rod_node died (exit code %d) during %s; its output is in %s" % (rc, what, NODE_LOG))


def start_master_and_node(extra_args=()):
    port = free_port()
    os.environ["ROS_MASTER_URI"] = "http://localhost:%d" % port
    procs = [subprocess.Popen(["roscore", "-p", str(port)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)]
    t_end = time.time() + 30
    while time.time() < t_end:
        try:
            xmlrpc.client.ServerProxy(os.environ["ROS_MASTER_URI"]).getPid("/bench")
            break
        except OSError:
            time.sleep(0.2)
    procs.append(start_node(extra_args))
    return procs


def stop(procs):
    for p in reversed(procs):
        if p.poll() is None:
            p.terminate()
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()


def restart_node(procs, extra_args):
    """Stops only the node (procs[1]) and starts a fresh one with @extra_args on the same master."""
    stop(procs[1:])
    procs[1:] = [start_node(extra_args)]


def med(xs):
    xs = [x for x in xs if x == x]
    return statistics.median(xs) if xs else float("nan")


def fmt(xs, scale=1.0, digits=3):
    xs = [x * scale for x in xs]
    if len(xs) == 1:
        return "%.*f" % (digits, xs[0])
    return "%.*f [%.*f-%.*f]" % (digits, med(xs), digits, min(xs), digits, max(xs))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--duration", type=float, default=5.0, help="s per measured phase")
    ap.add_argument("--flood-rate", type=float, default=10000.0, help="target rate of the flood publisher [Hz]")
    ap.add_argument("--out", default=os.path.join(HERE, "..", "docs", "node_performance.md"))
    ap.add_argument("--no-tf-compare", action="store_true", help="skip the publish_tf true/false flood comparison")
    ap.add_argument("--flood-child", nargs=2, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.flood_child:
        flood_child(float(a.flood_child[0]), float(a.flood_child[1]))
        return 0

    cpu, nproc, load0 = machine()
    procs = start_master_and_node()
    R = []
    tf_cmp = {}
    try:
        b = Bench(a)
        b.rtts(200)  # warm-up: connections, first solutions
        b.publish_at(1000, 1.0)
        time.sleep(0.5)
        for i in range(a.repeats):
            r = {}
            r["idle"] = b.idle(min(3.0, a.duration))
            rt = b.rtts(1000, 0.001)
            r["rtt_idle_p50"], r["rtt_idle_p99"] = quantile(rt, 0.5), quantile(rt, 0.99)
            r["lat100"] = b.latency(100, a.duration)
            r["lat1k"] = b.latency(1000, a.duration)
            r["flood"] = b.flood(a.duration)
            r["without"] = b.cpu_per_1000(False, 1000, a.duration)
            r["with"] = b.cpu_per_1000(True, 1000, a.duration)
            r["without_coil"] = b.cpu_per_1000(False, 1000, a.duration, COIL_MX)
            r["with_coil"] = b.cpu_per_1000(True, 1000, a.duration, COIL_MX)
            check_alive(procs, "repeat %d" % (i + 1))
            R.append(r)
            print("repeat %d/%d: lat100 p50 %.3f ms, lat1k p50 %.3f ms, rtt idle %.3f / flood %.3f ms, "
                  "cpu/1000 without %.1f with %.1f ms" %
                  (i + 1, a.repeats, 1e3 * r["lat100"]["p50"], 1e3 * r["lat1k"]["p50"], 1e3 * r["rtt_idle_p50"],
                   1e3 * r["flood"]["rtt_p50"], r["without"]["ms_per_1000"], r["with"]["ms_per_1000"]), flush=True)
        if not a.no_tf_compare:
            for tf in ("true", "false"):
                restart_node(procs, ["_publish_tf:=%s" % tf])
                b2 = b
                b2.connect()
                b2.rtts(50)
                time.sleep(0.5)
                rss0 = proc_rss_kb(b2.pid)
                f = b2.flood(12.0)
                c = b2.cpu_per_1000(False, 1000, a.duration)
                tf_cmp[tf] = {"cpu1000": c["ms_per_1000"], "rss0": rss0, "rss1": f["rss"], "cpu_share": f["cpu_share"], "rate": f["rate"],
                              "processed": f["processed"], "sent": f["sent"]}
                print("publish_tf %s: VmRSS %d -> %d kB, CPU %.0f%% of a core, %d of %d wrenches processed" %
                      (tf, rss0, f["rss"], 100 * f["cpu_share"], f["processed"], f["sent"]), flush=True)
    finally:
        stop(procs)
    load1 = machine()[2]
    write_report(a, R, tf_cmp, cpu, nproc, load0, load1)
    return 0


def write_report(a, R, tf_cmp, cpu, nproc, load0, load1):
    g = lambda f: [f(r) for r in R]
    ms = 1e3
    rows = [
        ("latency wrench -> Path, 100 Hz: p50 / p99 [ms]",
         "%s / %s" % (fmt(g(lambda r: r["lat100"]["p50"]), ms), fmt(g(lambda r: r["lat100"]["p99"]), ms))),
        ("latency wrench -> Path, 1 kHz: p50 / p99 [ms]",
         "%s / %s" % (fmt(g(lambda r: r["lat1k"]["p50"]), ms), fmt(g(lambda r: r["lat1k"]["p99"]), ms))),
        ("Paths received / wrenches sent, 100 Hz | 1 kHz [%]",
         "%s \\| %s" % (fmt(g(lambda r: 100.0 * r["lat100"]["received"] / r["lat100"]["sent"]), 1, 1),
                        fmt(g(lambda r: 100.0 * r["lat1k"]["received"] / r["lat1k"]["sent"]), 1, 1))),
        ("~solve round trip idle: p50 / p99 [ms]",
         "%s / %s" % (fmt(g(lambda r: r["rtt_idle_p50"]), ms), fmt(g(lambda r: r["rtt_idle_p99"]), ms))),
        ("~solve round trip during flood: p50 / p99 [ms]",
         "%s / %s" % (fmt(g(lambda r: r["flood"]["rtt_p50"]), ms), fmt(g(lambda r: r["flood"]["rtt_p99"]), ms))),
        ("**ratio flood / idle round trip, p50**",
         fmt(g(lambda r: r["flood"]["rtt_p50"] / r["rtt_idle_p50"]), 1, 2)),
        ("flood rate achieved (Python publisher, own process) [Hz]", fmt(g(lambda r: r["flood"]["rate"]), 1, 0)),
        ("wrenches solved during the flood (latest wins) [%]",
         fmt(g(lambda r: 100.0 * r["flood"]["processed"] / r["flood"]["sent"]), 1, 1)),
        ("node CPU share idle / 100 Hz / 1 kHz / flood [% of one core]",
         " / ".join(fmt(g(lambda r, k=k: 100.0 * (r[k]["cpu_share"])), 1, 1)
                    for k in ("idle", "lat100", "lat1k", "flood"))),
        ("node VmRSS idle / after 1 kHz / after flood [MB]",
         " / ".join(fmt(g(lambda r, k=k: r[k]["rss"] / 1024.0), 1, 1) for k in ("idle", "lat1k", "flood"))),
        ("node CPU per 1000 wrenches at 1 kHz, no subscriber on ~centerline/~markers [ms]",
         fmt(g(lambda r: r["without"]["ms_per_1000"]), 1, 1)),
        ("node CPU per 1000 wrenches at 1 kHz, subscribers on both [ms]",
         fmt(g(lambda r: r["with"]["ms_per_1000"]), 1, 1)),
        ("**ratio with / without subscribers**",
         fmt(g(lambda r: r["with"]["ms_per_1000"] / r["without"]["ms_per_1000"]), 1, 2)),
        ("**saving without subscribers** [% of the CPU with them]",
         fmt(g(lambda r: 100.0 * (1.0 - r["without"]["ms_per_1000"] / r["with"]["ms_per_1000"])), 1, 1)),
        ("coiled load (R = 2 mm): node CPU per 1000 wrenches at 1 kHz, no subscriber [ms]",
         fmt(g(lambda r: r["without_coil"]["ms_per_1000"]), 1, 1)),
        ("coiled load (R = 2 mm): node CPU per 1000 wrenches at 1 kHz, subscribers on both [ms]",
         fmt(g(lambda r: r["with_coil"]["ms_per_1000"]), 1, 1)),
        ("**coiled load: ratio with / without subscribers**",
         fmt(g(lambda r: r["with_coil"]["ms_per_1000"] / r["without_coil"]["ms_per_1000"]), 1, 2)),
        ("**coiled load: saving without subscribers** [% of the CPU with them]",
         fmt(g(lambda r: 100.0 * (1.0 - r["without_coil"]["ms_per_1000"] / r["with_coil"]["ms_per_1000"])), 1, 1)),
        ("wrenches solved in those runs, without \\| with [%]",
         "%s \\| %s" % (fmt(g(lambda r: 100.0 * r["without"]["processed"] / r["without"]["sent"]), 1, 1),
                        fmt(g(lambda r: 100.0 * r["with"]["processed"] / r["with"]["sent"]), 1, 1))),
    ]
    w = max(len(k) for k, _ in rows)
    print("\n%-*s  %s" % (w, "quantity (median [min-max] of %d repeats)" % len(R), "value"))
    for k, v in rows:
        print("%-*s  %s" % (w, k.replace("**", "").replace("\\|", "|"), v.replace("\\|", "|")))
    tf_lines = []
    if tf_cmp:
        for tf in ("true", "false"):
            c = tf_cmp[tf]
            tf_lines.append("| `publish_tf: %s` | %+.1f MB (%.1f -> %.1f) | %.0f %% | %.0f Hz | %.1f %% | %.0f |" % (
                tf, (c["rss1"] - c["rss0"]) / 1024.0, c["rss0"] / 1024.0, c["rss1"] / 1024.0, 100 * c["cpu_share"],
                c["rate"], 100.0 * c["processed"] / c["sent"], c["cpu1000"]))
            print("publish_tf %-5s: VmRSS %+.1f MB over a 12 s flood, CPU %.0f%% of a core; %.0f ms per 1000 "
                  "wrenches at 1 kHz" % (tf, (c["rss1"] - c["rss0"]) / 1024.0, 100 * c["cpu_share"], c["cpu1000"]))
    cmd = ("source $HELIX_ROD_WS/devel/setup.bash && /usr/bin/python3 scripts/bench_node.py --repeats %d "
           "--duration %g --flood-rate %g" % (a.repeats, a.duration, a.flood_rate))
    md = ["# helix_rod_node: load and performance", "",
          "Generated by `scripts/bench_node.py` on %s. Regenerate with:" % time.strftime("%Y-%m-%d %H:%M"), "",
          "```bash", "HELIX_ROD_WS=/tmp/ws_load bash scripts/run_tests.sh   # or any built workspace", cmd, "```", "",
          "Machine: %s, `nproc` = %s; load average %s at the start, %s at the end (the cores are shared, so "
          "absolute times are noisy: the **ratios** carry the claims)." % (cpu, nproc, load0, load1), "",
          "The node runs with its built-in defaults (adaptive sampling, tube and labels on, tf at 10 Hz), "
          "started by the script with its own roscore. The load is 20 N along +z and 6 N m about +x (plus a "
          "distinct 1e-5 N per message): R = 0.3 m, nearly straight over 40 mm, so the tube is one CYLINDER "
          "and the Path has few poses; the 'coiled load' rows use 0.04 N m instead (R = 2 mm, about 3 turns, "
          "a triangle-mesh tube). Latency is the arrival time of the `~centerline` Path in the Python "
          "client minus its header stamp, which the node copies from the wrench (set when sending): it includes "
          "rospy's send and receive costs. CPU share is utime+stime of the node from `/proc/<pid>/stat` over "
          "wall time. Each figure is the median over %d repeats, [min-max]." % len(R), "",
          "| quantity | value |", "|---|---|"]
    md += ["| %s | %s |" % (k, v) for k, v in rows]
    if tf_lines:
        md += ["", "## Flood with and without tf", "",
               "A fresh node under a 12 s flood, `publish_tf` true (default) and false. The node sends the tip "
               "and axis transforms on change at most 100 times a second (before that cap it sent them for every "
               "solved wrench: its own `tf2_ros::TransformListener` buffered the kHz stream for tf2's 10 s and "
               "the node grew by 5-12 MB in a flood, as did every other tf listener such as rviz). What remains "
               "is the CPU of sending at 100 Hz.", "",
               "| node | VmRSS growth in the flood | CPU share in the flood | flood rate | wrenches solved | "
               "CPU per 1000 wrenches at 1 kHz, no subscribers [ms] |", "|---|---|---|---|---|---|"]
        md += tf_lines
    md += ["", "The rostests `test/node/test_flood.test` (10 kHz C++ flood: service responsiveness, latest wins, "
           "VmRSS) and `test/node/test_concurrency.test` (4 clients x 1000 calls) check the same behaviour with "
           "assertions; their figures are printed in the test output (`rostest --text helix_rod test_flood.test`).",
           ""]
    out = os.path.abspath(a.out)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out, "w") as f:
        f.write("\n".join(md))
    print("\nwrote %s" % out)


if __name__ == "__main__":
    sys.exit(main())
