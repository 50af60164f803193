"""The statistical trial on a real distributed engine.

A HyperQueue local cluster (server and two one-core workers inside this process) runs the
trial as an array of shard tasks, each `bash shard-task.sh I`, the script that the Slurm
job array (trial.sbatch) runs too. Tasks are killed (SIGKILL to one task's radnav) or the
whole cluster is stopped mid-run; the unfinished tasks are resubmitted through the engine,
resume from their checkpoints, and `radnav lander merge` of the parts equals the
single-process run in every counter.

Only the CLI is read: the resume point is the descent that `montecarlo` names on stderr
when it resumes, the results are `montecarlo --json` and `merge --json`. Run by
tests/distributed/run (a venv with the pinned hyperqueue and pytest) against
target/release/radnav, or the binary named by RADNAV_BIN.
"""

import contextlib
import json
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest
from hyperqueue import Job
from hyperqueue.cluster import LocalCluster, WorkerConfig

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
DOCS = REPO / "docs" / "TRIALS.md"
SHARD_TASK = HERE / "shard-task.sh"
SBATCH = HERE / "trial.sbatch"
RADNAV = Path(os.environ.get("RADNAV_BIN", REPO / "target" / "release" / "radnav")).resolve()

# Small enough for two one-core workers in well under a minute per variant, long enough
# (a few seconds per shard, a checkpoint every 32 descents) that a kill lands mid-run.
DESCENTS = 16000
SHARDS = 4
TRIAL = {
    "TRIAL_PRESET": "paper-2mps",
    "TRIAL_DESCENTS": str(DESCENTS),
    "TRIAL_SEED": "7",
    "TRIAL_SHARDS": str(SHARDS),
    "TRIAL_THREADS": "1",
}
# Fields that legitimately differ between a sharded and a single run (docs/TRIALS.md).
IGNORED = {"wall_s", "threads", "ns_per_slot_per_core", "shard"}
# What `montecarlo --checkpoint` prints on stderr when it continues a checkpoint.
RESUME_NOTE = re.compile(r"resuming from .* at descent (\d+) of (\d+)\.\.(\d+)")
POLL_S = 0.01
DEADLINE_S = 120.0


def shard_slice(i, shards=SHARDS, descents=DESCENTS):
    return (i * descents // shards, (i + 1) * descents // shards)


def last_json_line(text):
    lines = [line for line in text.splitlines() if line.strip()]
    assert lines, "no output"
    return json.loads(lines[-1])


def comparable(summary):
    return {k: v for k, v in summary.items() if k not in IGNORED}


@pytest.fixture(scope="module")
def radnav():
    if not os.access(RADNAV, os.X_OK):
        pytest.fail(f"{RADNAV} is not an executable radnav; build it (cargo build --release -p radnav-cli) or set RADNAV_BIN")
    return RADNAV


@pytest.fixture(scope="module")
def reference(radnav):
    """The single-process run of the same trial."""
    out = subprocess.run(
        [str(radnav), "lander", "montecarlo", "--preset", TRIAL["TRIAL_PRESET"],
         "--descents", TRIAL["TRIAL_DESCENTS"], "--seed", TRIAL["TRIAL_SEED"],
         "--threads", "2", "--json"],
        check=True, capture_output=True, text=True, timeout=DEADLINE_S,
    )
    summary = last_json_line(out.stdout)
    assert summary["descents"] == DESCENTS
    return summary


def trial_dir(root, radnav_path):
    """A trial directory as docs/TRIALS.md sets one up (shard-task.sh copied into it), and
    the environment of its tasks: the trial's parameters and `radnav` first on PATH."""
    d = (root / "trial").resolve()
    (d / "logs").mkdir(parents=True)
    shutil.copy(SHARD_TASK, d / "shard-task.sh")
    shutil.copy(SBATCH, d / "trial.sbatch")
    bindir = root / "bin"
    bindir.mkdir()
    (bindir / "radnav").symlink_to(radnav_path)
    env = dict(TRIAL, PATH=f"{bindir}:{os.environ['PATH']}")
    return d, env


def shard_job(d, env, shards, attempt, explicit_index=True):
    """The HyperQueue job: one task per shard, `bash shard-task.sh I` in the trial
    directory. Without explicit_index the task takes its shard from HQ_TASK_ID, as a task
    of `hq submit --array` does."""
    job = Job(default_workdir=str(d), max_fails=None, name=f"radnav-trial-{attempt}")
    for i in shards:
        args = ["bash", "shard-task.sh"] + ([str(i)] if explicit_index else [])
        job.program(
            args,
            env=env,
            stdout=str(d / "logs" / f"{attempt}-{i}.out"),
            stderr=str(d / "logs" / f"{attempt}-{i}.err"),
        )
    return job


@contextlib.contextmanager
def cluster(server_dir, workers=2):
    c = LocalCluster(server_dir=str(server_dir))
    try:
        for _ in range(workers):
            c.start_worker(WorkerConfig(cores=1))
        yield c
    finally:
        c.stop()


def radnav_pids(d):
    """Shard index -> pid of every running radnav whose working directory is d."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
            if Path(argv[0].decode()).name != "radnav" or b"--checkpoint" not in argv:
                continue
            if Path(os.readlink(entry / "cwd")) != d:
                continue
            ckpt = argv[argv.index(b"--checkpoint") + 1].decode()
        except (OSError, IndexError, UnicodeDecodeError):
            continue
        m = re.fullmatch(r"ckpt/part-(\d+)\.ckpt", ckpt)
        if m:
            found[int(m.group(1))] = int(entry.name)
    return found


def wait_until(what, predicate, deadline_s=DEADLINE_S):
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(POLL_S)
    pytest.fail(f"timed out after {deadline_s} s waiting for {what}")


def resume_point(log):
    """The descent a resumed task continued at, from its stderr; None if it started anew."""
    m = RESUME_NOTE.search(log.read_text())
    return None if m is None else tuple(int(g) for g in m.groups())


def merged(radnav_path, d):
    parts = sorted(str(p) for p in (d / "parts").glob("part-*.json"))
    assert len(parts) == SHARDS, parts
    out = subprocess.run(
        [str(radnav_path), "lander", "merge", *parts, "--json"],
        check=True, capture_output=True, text=True, timeout=DEADLINE_S, cwd=d,
    )
    return last_json_line(out.stdout)


def wait_mid_run(d, pick):
    """Waits until some shard's radnav has written its checkpoint and has run on for a
    moment, its part not yet written; returns (shard, pid, largest number of radnav
    processes seen at once). pick(pids) chooses among the running shards."""
    seen_together = 0
    since = {}
    end = time.monotonic() + DEADLINE_S
    while time.monotonic() < end:
        pids = radnav_pids(d)
        seen_together = max(seen_together, len(pids))
        for i in pick(pids):
            if not (d / "ckpt" / f"part-{i}.ckpt").exists():
                continue
            assert not (d / "parts" / f"part-{i}.json").exists(), (
                f"shard {i} finished before it could be interrupted; raise DESCENTS"
            )
            since.setdefault(i, time.monotonic())
            if time.monotonic() - since[i] > 0.3:
                return i, pids[i], seen_together
        time.sleep(POLL_S)
    pytest.fail("no shard reached its first checkpoint in time")


def test_sigkill_one_task_then_resubmit_it_through_the_engine(tmp_path, radnav, reference):
    d, env = trial_dir(tmp_path, radnav)
    with cluster(tmp_path / "hq") as c:
        client = c.client()
        first = client.submit(shard_job(d, env, range(SHARDS), "first"))
        victim, pid, together = wait_mid_run(d, lambda pids: [i for i in pids if i == 1])
        os.kill(pid, signal.SIGKILL)
        assert not client.wait_for_jobs([first], raise_on_error=False)
        # The Python API numbers a job's tasks 0.. in order, so task id = shard index.
        assert set(client.get_failed_tasks(first)) == {victim}
        assert together >= 2, "the two workers never ran two shards at once"
        assert not (d / "parts" / f"part-{victim}.json").exists()
        assert (d / "ckpt" / f"part-{victim}.ckpt").exists()

        again = client.submit(shard_job(d, env, [victim], "resubmit"))
        assert client.wait_for_jobs([again], raise_on_error=False), (
            (d / "logs" / f"resubmit-{victim}.err").read_text()
        )

    start, end = shard_slice(victim)
    point = resume_point(d / "logs" / f"resubmit-{victim}.err")
    assert point is not None, "the resubmitted task did not resume from its checkpoint"
    at, lo, hi = point
    assert (lo, hi) == (start, end)
    assert start < at < end, f"resumed at descent {at}, not strictly inside {start}..{end}"
    print(f"shard {victim} killed by SIGKILL, resubmitted, resumed at descent {at} of {start}..{end}")
    for i in range(SHARDS):
        assert resume_point(d / "logs" / f"first-{i}.err") is None
    assert comparable(merged(radnav, d)) == comparable(reference)


def test_stop_the_cluster_then_resubmit_every_unfinished_task_on_a_new_one(tmp_path, radnav, reference):
    d, env = trial_dir(tmp_path, radnav)
    with cluster(tmp_path / "hq-1") as c:
        c.client().submit(shard_job(d, env, range(SHARDS), "first"))
        wait_mid_run(d, lambda pids: list(pids))
    # Stopping the cluster ends its workers' tasks.
    wait_until("the stopped cluster's radnav processes to end", lambda: not radnav_pids(d), 30.0)
    unfinished = [i for i in range(SHARDS) if not (d / "parts" / f"part-{i}.json").exists()]
    interrupted = [i for i in unfinished if (d / "ckpt" / f"part-{i}.ckpt").exists()]
    assert interrupted, "no shard was stopped mid-run"

    with cluster(tmp_path / "hq-2") as c:
        client = c.client()
        again = client.submit(shard_job(d, env, unfinished, "resubmit"))
        ok = client.wait_for_jobs([again], raise_on_error=False)
        assert ok, client.get_failed_tasks(again)

    midway = 0
    for i in unfinished:
        start, end = shard_slice(i)
        point = resume_point(d / "logs" / f"resubmit-{i}.err")
        if i in interrupted:
            assert point is not None, f"shard {i} had a checkpoint but did not resume from it"
            at, lo, hi = point
            assert (lo, hi) == (start, end)
            assert start < at <= end, f"shard {i} resumed at {at}, outside {start}..{end}"
            midway += at < end
            print(f"shard {i} stopped with the cluster, resubmitted, resumed at descent {at} of {start}..{end}")
        else:
            assert point is None, f"shard {i} had no checkpoint but says it resumed"
    assert midway >= 1, "no interrupted shard resumed strictly mid-slice"
    assert comparable(merged(radnav, d)) == comparable(reference)


# ---------------------------------------------------------------------------------------
# The Slurm script builds the same command line as the HyperQueue tasks.

FAKE_RADNAV = "#!/bin/sh\nprintf 'cwd=%s\\n' \"$PWD\"\nfor a in \"$@\"; do printf '%s\\n' \"$a\"; done\n"


@pytest.fixture
def fake_trial(tmp_path):
    fake = tmp_path / "fake-radnav"
    fake.write_text(FAKE_RADNAV)
    fake.chmod(0o755)
    return trial_dir(tmp_path, fake)


def slurm_argv(d, env, task_id, extra=None):
    """What trial.sbatch runs for SLURM_ARRAY_TASK_ID=task_id, started the way Slurm starts
    a batch step: in the submit directory, with the allocation's variables."""
    slurm_env = {k: v for k, v in env.items() if k != "TRIAL_THREADS"}
    slurm_env.update(
        SLURM_ARRAY_TASK_ID=str(task_id),
        SLURM_CPUS_PER_TASK=env["TRIAL_THREADS"],
        SLURM_SUBMIT_DIR=str(d),
    )
    slurm_env.update(extra or {})
    run_env = {k: v for k, v in os.environ.items() if not k.startswith(("TRIAL_", "SLURM_", "HQ_"))}
    run_env.update(slurm_env)
    out = subprocess.run(["bash", "trial.sbatch"], cwd=d, env=run_env, capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stderr
    return out.stdout.splitlines()


def test_slurm_script_and_shard_task_parse():
    for script in (SBATCH, SHARD_TASK):
        out = subprocess.run(["bash", "-n", str(script)], capture_output=True, text=True)
        assert out.returncode == 0, f"{script.name}: {out.stderr}"


def test_slurm_array_matches_the_default_shard_count(fake_trial):
    d, env = fake_trial
    array = re.search(r"^#SBATCH --array=(\d+)-(\d+)$", SBATCH.read_text(), re.M)
    assert array, "trial.sbatch has no --array=A-B directive"
    lo, hi = int(array.group(1)), int(array.group(2))
    defaults = {k: v for k, v in env.items() if not k.startswith("TRIAL_")}
    argv = slurm_argv(d, dict(defaults, TRIAL_THREADS="4"), hi)
    assert argv[argv.index("--shard") + 1] == f"{hi}/{hi - lo + 1}"
    assert lo == 0


def test_slurm_and_hyperqueue_tasks_run_the_same_command(fake_trial, tmp_path):
    d, env = fake_trial
    ids = [0, 1, SHARDS - 1]
    with cluster(tmp_path / "hq", workers=1) as c:
        client = c.client()
        explicit = client.submit(shard_job(d, env, ids, "explicit"))
        from_task_id = client.submit(shard_job(d, env, range(SHARDS), "taskid", explicit_index=False))
        assert client.wait_for_jobs([explicit, from_task_id], raise_on_error=False)
    for i in ids:
        hq = (d / "logs" / f"explicit-{i}.out").read_text().splitlines()
        assert hq == (d / "logs" / f"taskid-{i}.out").read_text().splitlines()
        assert hq == slurm_argv(d, env, i)
        start = hq.index("lander")
        assert hq[0] == f"cwd={d}"
        assert hq[start:] == [
            "lander", "montecarlo", "--preset", "paper-2mps", "--descents", str(DESCENTS),
            "--seed", "7", "--threads", "1", "--shard", f"{i}/{SHARDS}",
            "--checkpoint", f"ckpt/part-{i}.ckpt", "--out", f"parts/part-{i}.json",
        ]


@pytest.mark.parametrize("args,env,message", [
    ([], {}, "no shard index"),
    (["2x"], {}, "'2x' is not a non-negative integer"),
    ([], {"HQ_TASK_ID": "-1"}, "'-1' is not a non-negative integer"),
])
def test_shard_task_refuses_a_missing_or_bad_index(fake_trial, args, env, message):
    d, base = fake_trial
    run_env = {k: v for k, v in os.environ.items() if not k.startswith(("SLURM_", "HQ_"))}
    run_env.update(base, **env)
    out = subprocess.run(["bash", "shard-task.sh", *args], cwd=d, env=run_env, capture_output=True, text=True)
    assert out.returncode == 2
    assert message in out.stderr
    assert out.stdout == "", "radnav ran despite a bad index"


def test_the_docs_include_the_scripts_verbatim():
    docs = DOCS.read_text()
    for script in (SBATCH, SHARD_TASK):
        body = script.read_text()
        assert f"```sh\n{body}```" in docs, f"docs/TRIALS.md does not show {script.name} as it is"
