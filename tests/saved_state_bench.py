"""Benchmark (not a test): one thread's step speed from saved states, to
compare two trees of the engine on the same configurations (docs/
performance.md, "Current speed").

    # once, with either tree: states sheared to a strain of 0.3
    NUMBA_NUM_THREADS=1 .venv/bin/python tests/saved_state_bench.py save DIR 1.02 2.0
    # then in turns, each tree on its own PYTHONPATH:
    NUMBA_NUM_THREADS=1 PYTHONPATH=TREE .venv/bin/python tests/saved_state_bench.py time DIR 1.02 2.0

``time`` restores each state (``N = 1024``, ``phi = 0.65``, ``gammadot =
1e-4``, Heun), compiles, steps 200 steps, then times 7 runs of 300 steps in
process CPU time and prints the fastest and the median in particle-steps per
second, with the SHA-1 of the final positions: two trees that compute the
same bits print the same digest.
"""
import hashlib
import os
import pickle
import sys
import time

from engine import Scene, System


def main():
    if len(sys.argv) < 4 or sys.argv[1] not in ("save", "time"):
        sys.exit("usage: saved_state_bench.py save|time DIR ALPHA [ALPHA ...]")
    mode, folder, alphas = sys.argv[1], sys.argv[2], [float(a) for a in sys.argv[3:]]
    os.makedirs(folder, exist_ok=True)
    for alpha in alphas:
        scene = Scene(N=1024, alpha=alpha, phi=0.65, gammadot=1e-4)
        path = os.path.join(folder, f"state_{alpha}.pkl")
        if mode == "save":
            system = System.create(scene)
            system.advance_strain(0.3)
            with open(path, "wb") as handle:
                pickle.dump(system.state(), handle)
            continue
        with open(path, "rb") as handle:
            system = System(scene, pickle.load(handle))
        system.compile_kernels()
        system.advance_steps(200)
        seconds = []
        for _ in range(7):
            start = time.process_time()
            system.advance_steps(300)
            seconds.append(time.process_time() - start)
        seconds.sort()
        digest = hashlib.sha1(system.pos.tobytes()).hexdigest()[:12]
        print(f"alpha {alpha}: {300 * scene.N / seconds[0]:.3e} fastest, "
              f"{300 * scene.N / seconds[3]:.3e} median particle-steps/s, pos {digest}",
              flush=True)


if __name__ == "__main__":
    main()
