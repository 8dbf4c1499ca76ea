# Reliability probes against one graspd binary (BENCHMARKS.md, "Reliability probes"): four 31 MB
# bodies of a million grasps at once, eight 16 MB uploads at once, and 2100 sockets holding half a
# request header under `prlimit --nofile=2000`; the answers, /healthz meanwhile, and the RSS.
# Usage: python3 scripts/reliability.py BIN [grasps,uploads,sockets]   (ports 18680-18681)
import json, os, socket, subprocess, sys, tempfile, threading, time, urllib.request, urllib.error, resource
BIN = sys.argv[1]
d = tempfile.mkdtemp()
port, gport = 18680, 18681
env = dict(os.environ)
srv = subprocess.Popen(["prlimit", "--nofile=2000", BIN, "serve", "--http-addr", f"127.0.0.1:{port}", "--grpc-addr", f"127.0.0.1:{gport}",
                        "--store", f"{d}/data", "--no-preload", "--compute-threads", "2"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
while b"listening" not in srv.stdout.readline():
    pass
pid = srv.pid
def status(field):
    # prlimit execs the server: same pid.
    for line in open(f"/proc/{pid}/status"):
        if line.startswith(field):
            return int(line.split()[1]) // 1024  # MB
def req(method, path, body=None, ctype=None, timeout=60):
    r = urllib.request.Request(f"http://127.0.0.1:{port}{path}", data=body, method=method)
    if ctype: r.add_header("content-type", ctype)
    t0 = time.time()
    try:
        with urllib.request.urlopen(r, timeout=timeout) as resp:
            return resp.status, resp.read(), time.time() - t0
    except urllib.error.HTTPError as e:
        return e.code, e.read(), time.time() - t0
    except Exception as e:
        return None, str(e).encode(), time.time() - t0
out = {"bin": BIN}
box = open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "meshes", "box.stl"), "rb").read()
s, b, _ = req("POST", "/v1/meshes?name=box.stl", box)
mid = json.loads(b)["id"]
out["rss_start_mb"] = status("VmRSS")
PROBES = sys.argv[2].split(",") if len(sys.argv) > 2 else ["grasps", "uploads", "sockets"]
# 1. A 31 MB body of a million tiny grasps, four at once.
if "grasps" in PROBES:
  body = ('{"grasps":[' + ",".join(['{"contacts":[[0,0,0],[1,0,0]]}'] * 1_000_000) + "]}").encode()
  res = []
  def post():
      res.append(req("POST", f"/v1/meshes/{mid}/score", body, "application/json"))
  ts = [threading.Thread(target=post) for _ in range(4)]
  hz = []
  for t in ts: t.start()
  while any(t.is_alive() for t in ts):
      hz.append(req("GET", "/healthz", timeout=30)[2]); time.sleep(0.05)
  for t in ts: t.join()
  out["million_grasps"] = {"statuses": sorted(set(r[0] for r in res)), "slowest_s": round(max(r[2] for r in res), 2),
                           "healthz_slowest_s": round(max(hz), 3), "rss_peak_mb": status("VmHWM"), "rss_after_mb": status("VmRSS")}
# 2. Eight 16 MB uploads at once (a tetrahedron padded with comments).
if "uploads" in PROBES:
  def obj(k):
      s = f"# {k}\nv 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
      return (s + ("# " + "x" * 1021 + "\n") * (16 * 1024)).encode()
  files = [obj(k) for k in range(8)]
  res = []
  def up(k):
      res.append(req("POST", f"/v1/meshes?name=big{k}.obj", files[k]))
  before = status("VmHWM")
  ts = [threading.Thread(target=up, args=(k,)) for k in range(8)]
  for t in ts: t.start()
  for t in ts: t.join()
  out["uploads_8x16MB"] = {"statuses": sorted(set(r[0] for r in res)), "rss_peak_mb": status("VmHWM"), "rss_after_mb": status("VmRSS")}
# 3. 2100 sockets with half a request header, under --nofile=2000.
if "sockets" in PROBES:
  socks = []
  for i in range(2100):
      try:
          c = socket.create_connection(("127.0.0.1", port), timeout=2)
          c.sendall(b"GET /healthz HTTP/1.1\r\nhost: x\r\nx-slow: ")
          socks.append(c)
      except Exception:
          break
  time.sleep(0.5)
  during = req("GET", "/healthz", timeout=5)
  t0 = time.time()
  def closed(c):
      c.setblocking(False)
      try:
          return c.recv(4096) == b""
      except BlockingIOError:
          return False
      except Exception:
          return True
  n_closed = 0
  while time.time() - t0 < 15:
      n_closed = sum(closed(c) for c in socks)
      if n_closed == len(socks): break
      time.sleep(0.5)
  after = req("GET", "/healthz", timeout=5)
  out["slow_sockets"] = {"opened": len(socks), "healthz_while_held": during[0], "closed_by_server_within_s": round(time.time() - t0, 1),
                         "closed": n_closed, "healthz_after": after[0]}
  for c in socks: c.close()
srv.terminate(); srv.wait()
print(json.dumps(out))
