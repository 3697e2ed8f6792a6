"""Boundary-adaptive sweeps: the rounds of :mod:`.refinement` run as chunk tasks.

Every controller is refined on its own outcomes, all of them round by round: a round's
states are split into chunks of at most ``chunk_size`` states (:class:`RoundChunk`), run on
the executor (local devices or Dask), journaled as they finish, and written to the file in
the round's order once the round is complete. A round depends only on the outcomes of the
rounds before it, so a resumed sweep replays the journaled chunks and computes the others:
the result is the same file as an uninterrupted run's.
"""

import hashlib
import json

import numpy as np

from vhip_jax.core.mirror import mirror_problems
from vhip_jax.core.outcomes import Outcome
from vhip_jax.sweep.chunk_task import RoundChunk
from vhip_jax.sweep.progress import state_bar
from vhip_jax.sweep.refinement import Refinement, RefineChecks, zero_lines


#: Fingerprint keys that do not change which states a sweep integrates: not in the seed.
_NOT_IN_SEED = ("chunk_size", "executor")


def audit_seed(fingerprint: str) -> int:
    """The audit's random seed: 64 bits of the SHA-256 of the sweep's fingerprint, less the
    chunk size and the executor, so that neither changes the states audited."""
    resolved = {k: v for k, v in json.loads(fingerprint).items() if k not in _NOT_IN_SEED}
    digest = hashlib.sha256(json.dumps(resolved, sort_keys=True).encode()).digest()
    return int.from_bytes(digest[:8], "little")


def round_chunks(round_number: int, indices: np.ndarray, chunk_size: int) -> list:
    """A round's sorted indices cut into :class:`RoundChunk` of at most ``chunk_size``."""
    return [
        RoundChunk(round_number, part, indices[start : start + chunk_size])
        for part, start in enumerate(range(0, len(indices), chunk_size))
    ]


def refine_checks(store, controller) -> RefineChecks:
    """The checks of one controller's refinement (:class:`RefineChecks`): its closed-form
    region (with limits, only its outside: the closed forms ignore limits, so the region
    holds the states the limits remove and only a balanced state outside it is in
    question), the mirror where grid, foot and law allow it, and the lines near ``x0 = 0``
    on a point foot."""
    config = store.config
    settings, foot = config.refine, config.settings.foot
    region = store.paired_region(controller.name) if settings.closed_form_check else None
    limited = region is not None and config.settings.limits.any
    mirror = controller.mirror_symmetric and not mirror_problems(config.grid.axes, foot)
    lines = None
    if settings.zero_lines and foot.is_point:
        lines = (zero_lines(config.grid.axes["x0"], settings.coarse_along(0)),)
    return RefineChecks(
        closed_form=region,
        balanced=int(Outcome.BALANCED),
        mirror=mirror,
        lattice_lines=lines,
        outside_only=limited,
    )


def run_refined(store, executor, progress: bool) -> bool:
    """The rounds of every controller, into ``store`` (a
    :class:`~vhip_jax.sweep.refined_store.RefinedStore` whose :meth:`prepare` ran); returns
    whether the file is complete.

    The controllers' rounds are pipelined: as soon as one controller's round is written
    and its next round chosen, that round goes to the devices, which then integrate it
    while the next controllers' rounds are written and refined in Python (on fig6_fine
    the painting and the writes are as long as the integration). The file is written in
    the same order as without: round by round, the controllers in their order."""
    config = store.config
    shape, chunk_size = config.grid.shape, config.chunk_size
    seed = audit_seed(store.fingerprint)
    total_states = config.grid.size * len(store.names)
    store.create()
    with store.writing(), _RoundBar(total_states, progress) as bar:
        store.write_closed_forms()
        refinements = {
            c.name: Refinement(shape, config.refine, seed, refine_checks(store, c))
            for c in store.controllers
        }

        def started(round_number: int, name: str, indices) -> _LawRound | None:
            if not indices.size:
                return None
            phase = refinements[name].phase
            return _LawRound(store, executor, round_number, name, phase, indices, chunk_size)

        rounds = {name: started(0, name, r.first_round()) for name, r in refinements.items()}
        round_number = 0
        while any(rounds.values()):
            running = {name: law for name, law in rounds.items() if law is not None}
            phases = {name: law.phase for name, law in running.items()}
            bar.start_round(round_number, phases, sum(law.indices.size for law in running.values()))
            rounds = {}
            for name, law in running.items():
                arrays, seconds = law.collect(bar)
                store.write_round(name, round_number, law.phase, law.indices, arrays, seconds)
                refinement = refinements[name]
                audits_before = len(refinement.audits)
                indices = refinement.next_round(arrays["outcome"])
                if law.phase == "audit":
                    last = refinement.audits[audits_before - 1]
                    store.write_audit(name, audits_before - 1, last["sample"], last["mismatches"])
                rounds[name] = started(round_number + 1, name, indices)
            round_number += 1
        return store.finish_refined(refinements)


class _LawRound:
    """One controller's round, its chunks started at once: from the journal where it
    holds them, else on the executor (and journaled as they are collected)."""

    def __init__(self, store, executor, round_number, name, phase, indices, chunk_size):
        self.store, self.name, self.phase, self.indices = store, name, phase, indices
        self.chunks = round_chunks(round_number, indices, chunk_size)
        self.journaled, tasks = {}, []
        for chunk in self.chunks:
            found = store.journaled_chunk(name, chunk)
            if found is None:
                tasks.append((name, chunk))
            else:
                self.journaled[chunk.part] = found
        self.computed = executor.run(store.config.text, tasks) if tasks else iter(())

    def collect(self, bar) -> tuple[dict, float]:
        """Wait for every chunk (journaling the computed ones): the round's arrays in its
        indices' order, and its seconds."""
        results, seconds = {}, 0.0
        for part, (arrays, spent) in self.journaled.items():
            results[part] = arrays
            seconds += spent
            bar.done(self.name, len(arrays["outcome"]))
        for name, chunk, arrays, spent in self.computed:
            self.store.journal_chunk(name, chunk, arrays, spent)
            results[chunk.part] = arrays
            seconds += spent
            bar.done(name, len(chunk.indices))
        parts = [results[chunk.part] for chunk in self.chunks]
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}, seconds


class _RoundBar:
    """The progress bar of a refined sweep: the round and its phase, the states
    integrated so far and their share of the grid (every controller)."""

    def __init__(self, total_states: int, progress: bool):
        self.total_states = total_states
        self.integrated = 0
        self.bar = state_bar(0, progress, "refine")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.bar.close()

    def start_round(self, round_number: int, phases: dict, states: int) -> None:
        kinds = sorted(set(phases.values()) - {"done"})
        self.bar.total += states
        self.bar.set_description(f"round {round_number} ({', '.join(kinds)})")
        self.bar.refresh()

    def done(self, name: str, states: int) -> None:
        self.integrated += states
        share = self.integrated / self.total_states
        self.bar.set_postfix_str(f"{name}, integrated {self.integrated:,} = {share:.2%}")
        self.bar.update(states)
