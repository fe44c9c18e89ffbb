"""The machine side of a fair timing: wait for an idle machine, run one renderer
in its own process, and measure how much CPU other processes took meanwhile.

On a machine with few cores (the benchmark was made on 2) a compiler or another
benchmark running alongside changes every figure, so each renderer starts only
once the whole machine has been idle for a moment, and its result records how
many cores the rest of the machine used while it ran.
"""
import os
import resource
import subprocess
import time


def _busy_seconds():
    """CPU seconds the whole machine has spent busy since boot (all but idle and
    iowait, summed over cores), from the first line of /proc/stat."""
    with open("/proc/stat") as f:
        ticks = [int(x) for x in f.readline().split()[1:9]]
    return (sum(ticks) - ticks[3] - ticks[4]) / os.sysconf("SC_CLK_TCK")


def _own_cpu_seconds():
    """CPU seconds of this process and of its finished children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def busy_cores(window_s=3.0):
    """Cores the machine kept busy, on average, over the next window_s seconds."""
    b0, t0 = _busy_seconds(), time.perf_counter()
    time.sleep(window_s)
    return (_busy_seconds() - b0) / (time.perf_counter() - t0)


def wait_until_idle(max_cores, timeout_s, window_s=3.0):
    """Block until the machine used fewer than max_cores over one window, or until
    timeout_s has passed. Returns {"idle": bool, "waited_s", "busy_cores"}."""
    t0 = time.perf_counter()
    while True:
        cores = busy_cores(window_s)
        waited = time.perf_counter() - t0
        if cores < max_cores or waited >= timeout_s:
            return {"idle": cores < max_cores, "waited_s": round(waited, 1),
                    "busy_cores": round(cores, 2)}
        time.sleep(1.0)


def run_measured(cmd, idle_cores, idle_timeout_s, cwd=None, env=None):
    """Wait for an idle machine, then run cmd to completion.

    Returns the exit code, stdout, stderr, wall time, the idle check, and
    others_cores: the machine's busy CPU time during the run minus that of this
    process and cmd, per second of wall time (0: the renderer had the machine to
    itself; 1: something else kept one core busy)."""
    idle = wait_until_idle(idle_cores, idle_timeout_s)
    busy0, own0, t0 = _busy_seconds(), _own_cpu_seconds(), time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, env=env)
    wall = time.perf_counter() - t0
    others = (_busy_seconds() - busy0) - (_own_cpu_seconds() - own0)
    return {"rc": proc.returncode, "stdout": proc.stdout, "stderr": proc.stderr,
            "wall_s": round(wall, 3), "idle_before": idle,
            "others_cores": round(max(0.0, others) / wall, 2) if wall > 0 else None}


def _cpuinfo_fields():
    """The first processor's fields in /proc/cpuinfo (empty where there is none)."""
    fields = {}
    try:
        with open("/proc/cpuinfo") as f:
            for ln in f:
                if not ln.strip():
                    break
                key, _, value = ln.partition(":")
                fields[key.strip()] = value.strip()
    except OSError:
        pass
    return fields


def cpu_model():
    """The CPU's model name (lscpu, else /proc/cpuinfo), with its family, model and
    widest vector extension (a virtual machine's model name is often just the vendor's
    line, e.g. "AMD EPYC", whichever generation it is), and the usable core count."""
    name = None
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        name = next((ln.split(":", 1)[1].strip() for ln in out.splitlines()
                     if ln.startswith("Model name:")), None)
    except OSError:
        pass
    info = _cpuinfo_fields()
    name = name or info.get("model name") or "unknown CPU"
    details = []
    if "cpu family" in info and "model" in info:
        details.append(f"family {info['cpu family']} model {info['model']}")
    flags = set(info.get("flags", "").split())
    if "avx512f" in flags:
        details.append("AVX-512")
    elif "avx2" in flags:
        details.append("AVX2")
    if details:
        name = f"{name} ({', '.join(details)})"
    return name, len(os.sched_getaffinity(0))
