#!/usr/bin/env python3
# tait submit on a real Slurm (ctest slurm.submit, label slurm): starts a single-node cluster of
# its own in a scratch folder (munged with its own key and socket, slurmctld and slurmd with a
# private slurm.conf, ports, state, spool, pid and log files; no system service is touched), runs
# the preview scene through `tait submit` with 3 meshing tasks and a simulation budget short
# enough that the simulation becomes a chain of jobs, waits for the chain, and compares the
# outputs with `tait run` on one machine: caches and meshes byte for byte, the merged report
# apart from timings, thread counts and host names. Stops every daemon it started (by their pid
# files) whatever happens. Installs nothing: scripts/install-deps brings slurm-wlm and munge.
# Exits 77 (ctest: skipped) with one line when it cannot start the daemons (not root, Slurm
# missing, or a daemon that does not come up: the line names it and its log).
import argparse
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time

parser = argparse.ArgumentParser()
parser.add_argument("--tait", required=True)
parser.add_argument("--source-dir", required=True)
parser.add_argument("--work", required=True)
parser.add_argument("--frames", type=int, default=24, help="frames of the preview scene to run")
args = parser.parse_args()

PROGRAMS = ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "scontrol", "sinfo")
missing = [p for p in PROGRAMS if not shutil.which(p) and not os.path.exists("/usr/sbin/" + p)]
if missing:
    print("SKIP: Slurm is not installed (missing " + ", ".join(missing) + "; scripts/install-deps installs slurm-wlm and munge)")
    sys.exit(77)
if os.geteuid() != 0:
    print("SKIP: starting a private Slurm cluster needs root (SlurmUser=root); run as root to test tait submit")
    sys.exit(77)


def program(name):
    return shutil.which(name) or "/usr/sbin/" + name


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAIL: " + message)


work = os.path.abspath(args.work)
shutil.rmtree(work, ignore_errors=True)
cluster = os.path.join(work, "cluster")
for sub in ("state", "spool", "log", "munge"):
    os.makedirs(os.path.join(cluster, sub))
key = os.path.join(cluster, "munge", "munge.key")
with open(key, "wb") as f:
    f.write(os.urandom(1024))
os.chmod(key, 0o400)
socket_path = os.path.join(cluster, "munge", "munge.socket")
host = socket.gethostname().split(".")[0]
conf = os.path.join(cluster, "slurm.conf")
with open(conf, "w") as f:
    f.write(f"""# A private single-node cluster for tait's test (tests/pipeline/test_slurm.py)
ClusterName=taittest
SlurmctldHost={host}
SlurmUser=root
SlurmdUser=root
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
AuthType=auth/munge
AuthInfo=socket={socket_path}
CredType=cred/munge
StateSaveLocation={cluster}/state
SlurmdSpoolDir={cluster}/spool
SlurmctldPidFile={cluster}/slurmctld.pid
SlurmdPidFile={cluster}/slurmd.pid
SlurmctldLogFile={cluster}/log/slurmctld.log
SlurmdLogFile={cluster}/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName={host} CPUs={os.cpu_count()} State=UNKNOWN
PartitionName=tait Nodes=ALL Default=YES MaxTime=INFINITE State=UP
""")
env = dict(os.environ, SLURM_CONF=conf)
pid_files = [os.path.join(cluster, "slurmd.pid"), os.path.join(cluster, "slurmctld.pid"),
             os.path.join(cluster, "munge", "munged.pid")]


def stop_daemons():
    subprocess.run([program("scancel"), "--user=root"], env=env, capture_output=True)
    for pid_file in pid_files:
        try:
            pid = int(open(pid_file).read().strip())
        except (OSError, ValueError):
            continue
        try:
            os.kill(pid, signal.SIGTERM)
            for _ in range(50):
                time.sleep(0.1)
                os.kill(pid, 0)
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def show_logs():
    for log in ("log/slurmctld.log", "log/slurmd.log"):
        path = os.path.join(cluster, log)
        if os.path.exists(path):
            print("--- " + log)
            print(open(path).read()[-2000:])


def run(cmd, expect=0, **kw):
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, **kw)
    if done.returncode != expect:
        print("$ " + " ".join(cmd))
        print(done.stdout[-2000:], done.stderr[-2000:])
        raise SystemExit(f"FAIL: exit status {done.returncode}, expected {expect}")
    return done


def wait_for(condition, seconds, what):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(1)
    raise SystemExit(f"FAIL: {what} within {seconds} s")


def start(cmd, log):
    """Starts a daemon; one that will not start means this machine cannot host the test cluster."""
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if done.returncode != 0:
        stop_daemons()
        print(f"SKIP: {os.path.basename(cmd[0])} did not start (status {done.returncode}: "
              f"{(done.stderr or done.stdout).strip()[:200]}; log {log})")
        sys.exit(77)


try:
    start([program("munged"), "--key-file=" + key, "--socket=" + socket_path, "--force",
           "--pid-file=" + pid_files[2], "--log-file=" + os.path.join(cluster, "munge", "munged.log"),
           "--seed-file=" + os.path.join(cluster, "munge", "seed")], os.path.join(cluster, "munge", "munged.log"))
    start([program("slurmctld"), "-f", conf], os.path.join(cluster, "log", "slurmctld.log"))
    start([program("slurmd"), "-f", conf], os.path.join(cluster, "log", "slurmd.log"))

    def node_idle():
        done = subprocess.run([program("sinfo"), "-h", "-o", "%T"], env=env, capture_output=True, text=True)
        return done.returncode == 0 and "idle" in done.stdout

    deadline = time.monotonic() + 60
    while not node_idle():
        if time.monotonic() > deadline:
            stop_daemons()
            print(f"SKIP: the Slurm node did not come up idle within 60 s (logs in {cluster}/log)")
            sys.exit(77)
        time.sleep(1)

    scene = os.path.join(args.source_dir, "data/scenes/corner_dam_break_preview.json")
    out = os.path.join(work, "submitted")
    started = time.monotonic()
    # A budget of 8 s per simulation job: 24 frames take several jobs (6 on the 2-core machine).
    done = run([args.tait, "submit", scene, "-o", out, "--tasks", "3", "--frames", str(args.frames),
                "--time-limit", "10", "--sim-time-budget", "8", "--quiet"])
    sim_job, mesh_job, merge_job = done.stdout.split()
    submitted = json.load(open(os.path.join(out, "slurm", "submit.json")))
    check(submitted["jobs"] == {"simulate": sim_job, "mesh": mesh_job, "merge": merge_job}, f"submit.json jobs {submitted['jobs']}")

    def chain_done():
        queue = subprocess.run([program("squeue"), "-h", "-o", "%i"], env=env, capture_output=True, text=True)
        return queue.returncode == 0 and not queue.stdout.strip() and os.path.exists(os.path.join(out, "mesh", "report.json"))

    try:
        wait_for(chain_done, 600, "the job chain finishes with a merged report")
    except SystemExit:
        show_logs()
        subprocess.run([program("squeue")], env=env)
        raise
    chain_seconds = time.monotonic() - started
    chain = open(os.path.join(out, "slurm", "simulation-jobs")).read().split()
    check(len(chain) >= 2, f"the simulation ran as one job ({chain}); the budget should have chained it")
    run_json = json.load(open(os.path.join(out, "cache", "run.json")))
    check(run_json["finished"] and run_json.get("resumed_after_frame", -1) >= 0, "the chain's last job finished a resumed run")
    # Meshing started before the simulation ended: the first chunk's task finished (between two
    # jobs of the chain, on this one node) before the last job wrote the final run.json.
    first_chunk = os.path.getmtime(os.path.join(out, "slurm", "mesh-report-0.json"))
    check(first_chunk < os.path.getmtime(os.path.join(out, "cache", "run.json")),
          "the first meshing task only finished after the whole simulation")

    local = os.path.join(work, "local")
    started = time.monotonic()
    run([args.tait, "run", scene, "-o", local, "--frames", str(args.frames), "--quiet"])
    local_seconds = time.monotonic() - started
    for sub in ("cache", "mesh"):
        names = sorted(n for n in os.listdir(os.path.join(local, sub)) if n.startswith("frame_"))
        check(len(names) == args.frames, f"{sub}: {len(names)} frames")
        check(names == sorted(n for n in os.listdir(os.path.join(out, sub)) if n.startswith("frame_")), f"{sub}: the same files")
        for name in names:
            a = open(os.path.join(local, sub, name), "rb").read()
            b = open(os.path.join(out, sub, name), "rb").read()
            check(a == b, f"{sub}/{name} differs from one machine's")

    def strip(report, folder):
        for key in ("wall_seconds", "threads", "host", "tasks"):
            report.pop(key, None)
        for frame in report["frames"]:
            for key in ("wall_seconds", "seconds"):
                frame.pop(key, None)
            for key in ("input", "output"):
                frame[key] = frame[key].replace(folder, "OUT")
        return report

    merged = json.load(open(os.path.join(out, "mesh", "report.json")))
    check(len(merged["tasks"]) == 3, f"merged from {len(merged['tasks'])} tasks")
    check(strip(merged, out) == strip(json.load(open(os.path.join(local, "mesh", "report.json"))), local),
          "the merged report differs from one machine's beyond timings, threads and hosts")
    print(f"slurm.submit: {args.frames} frames, simulation chain of {len(chain)} jobs, 3 meshing tasks: "
          f"{chain_seconds:.1f} s from submit to merged report; tait run on one machine {local_seconds:.1f} s")
finally:
    stop_daemons()

if failures:
    raise SystemExit(f"{len(failures)} checks failed")
print("slurm.submit: all checks passed")
