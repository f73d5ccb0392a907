"""Where a sweep's cells run (tools/sweep.py): each engine takes the cells
to run and yields (cell, result) as each finishes, in whatever order they
do; the results are the same either way (a cell is deterministic).

- `local`: a pool of worker processes on this machine that live across
  cells (the native code loaded once a worker), Ctrl-C left to the sweep,
  which stops the workers.
- `ray`: tasks on a Ray instance -- a local one started or joined
  (`auto`), or a cluster (`HOST:PORT`).  The images and scripts travel in
  Ray's object store by their hash and are written on the worker's side
  under that hash; on a cluster the project goes as the job's runtime
  environment (its working directory, less the virtual environment and
  the build folders).  Ray is an optional extra: `pip install .[cluster]`.
"""
from __future__ import annotations

import concurrent.futures as cf
import hashlib
import multiprocessing
import os
import tempfile

from scara86.tools.sweep_cell import FILE_AXES, cell_files


def _quiet_worker() -> None:
    """A worker leaves Ctrl-C to the sweep (which keeps what finished and
    stops the workers itself)."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _worker(params: dict, seconds: float) -> dict:
    from scara86.tools.sweep_cell import run_cell
    try:
        return run_cell(params, seconds)
    except Exception as e:                  # (one cell's failure is its result, not the sweep's end)
        return {"error": f"{type(e).__name__}: {e}"}


def local(todo: list, seconds: float, jobs: int):
    pool = cf.ProcessPoolExecutor(max_workers=min(jobs, len(todo)), initializer=_quiet_worker,
                                  mp_context=multiprocessing.get_context("spawn"))
    futures = {pool.submit(_worker, c.params, seconds): c for c in todo}
    finished = False
    try:
        for fut in cf.as_completed(futures):
            yield futures[fut], fut.result()
        finished = True
    finally:
        if finished:
            pool.shutdown()
        else:
            for fut in futures:
                fut.cancel()
            # (the cells under way are dropped: their workers are stopped,
            # not waited for -- the pool has no public way to)
            for proc in list(getattr(pool, "_processes", {}).values()):
                proc.terminate()
            pool.shutdown(wait=False, cancel_futures=True)


# --- Ray ---------------------------------------------------------------------
def _shipped_files(params: dict) -> list:
    """(axis, file name, bytes) of the files a cell reads: its script and
    images, and a main image's symbol map beside it."""
    out = []
    for axis, path in cell_files(params).items():
        with open(path, "rb") as f:
            out.append((axis, os.path.basename(path), f.read()))
        if axis == "main_rom":
            mp = os.path.splitext(path)[0] + ".map.json"
            if os.path.exists(mp):
                with open(mp, "rb") as f:
                    out.append(("main_map", os.path.basename(mp), f.read()))
    return out


def _materialize(files: list) -> dict:
    """On the worker: each shipped file written under its content's hash (a
    main image and its map together, named to match); the paths by axis."""
    import ray
    base = os.path.join(tempfile.gettempdir(), "scara86-sweep-files")
    blobs = [(axis, name, ray.get(ref)) for axis, name, ref in files]
    digest = {axis: hashlib.sha256(data).hexdigest()[:16] for axis, _, data in blobs}
    paths = {}
    for axis, name, data in blobs:
        if axis in ("main_rom", "main_map"):
            d = os.path.join(base, f"main-{digest['main_rom']}-{digest.get('main_map', 'nomap')}")
            fname = "image.rom" if axis == "main_rom" else "image.map.json"
        else:
            d, fname = os.path.join(base, digest[axis]), name
        os.makedirs(d, exist_ok=True)
        path = os.path.join(d, fname)
        if not os.path.exists(path):
            tmp = path + f".{os.getpid()}.tmp"
            with open(tmp, "wb") as f:
                f.write(data)
            os.replace(tmp, path)               # (two workers writing the same file: either is the file)
        if axis != "main_map":
            paths[axis] = path
    return paths


def _ray_cell(params: dict, files: list, seconds: float) -> dict:
    return _worker({**params, **_materialize(files)}, seconds)


def _runtime_env() -> dict:
    """The project as a cluster job's working directory."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    return {"working_dir": root,
            "excludes": [".venv", ".git", "build", "firmware/build", "*.out", "__pycache__", "*.nvram"]}


def ray_engine(todo: list, seconds: float, address: str):
    try:
        import ray
    except ImportError:
        raise RuntimeError("--ray needs Ray: pip install '.[cluster]' (or ray itself)") from None
    if address == "auto":
        try:
            ray.init(address="auto", include_dashboard=False, log_to_driver=False)
        except ConnectionError:
            ray.init(include_dashboard=False, log_to_driver=False)      # (none running: a local one)
    else:
        ray.init(address=address, runtime_env=_runtime_env(), include_dashboard=False, log_to_driver=False)
    task = ray.remote(num_cpus=1, max_retries=0)(_ray_cell)
    refs = {}                                  # content hash -> the object store's copy (each file sent once)
    pending = {}
    try:
        for c in todo:
            files = []
            for axis, name, data in _shipped_files(c.params):
                h = hashlib.sha256(data).hexdigest()
                if h not in refs:
                    refs[h] = ray.put(data)
                files.append((axis, name, refs[h]))
            params = {k: v for k, v in c.params.items() if k not in FILE_AXES}
            pending[task.remote(params, files, seconds)] = c
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                yield pending.pop(ref), ray.get(ref)
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        ray.shutdown()
