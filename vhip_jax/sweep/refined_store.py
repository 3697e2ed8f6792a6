"""The result file and journal of a boundary-adaptive sweep (``[refine]``).

As for a full sweep (:class:`~vhip_jax.sweep.store.ResultStore`), every finished chunk goes
to the journal first. The HDF5 file then gets, at the end of each round, the fields of the
round's integrated states appended to the resizable datasets of ``/<controller>/integrated``
(in the round's sorted index order, so the file does not depend on the chunk size, the
order in which chunks finish or an interruption) and a row of the round table; at the end,
the dense ``outcome``, ``balanced`` and ``simulated`` arrays and the audit's summary.

A resumed sweep always rebuilds the file: the rounds are replayed from the journal, which
holds each chunk's indices and arrays.
"""

import json

import h5py
import numpy as np

from vhip_jax.closed_forms import CLOSED_FORMS, REGION
from vhip_jax.core.outcomes import Outcome
from vhip_jax.core.result_fields import RESULT_FIELDS
from vhip_jax.sweep.result_layout import (
    CLOSED_FORM_GROUP,
    INTEGRATED_GROUP,
    PROGRESS_GROUP,
    REFINE_GROUP,
    REFINE_PHASES,
    REQUIRED_FIELDS,
    SIMULATED,
)
from vhip_jax.sweep.store import ResultStore, closed_form_block, stored_closed_forms
from vhip_jax.sweep.whole_chunks import write_whole_chunks

#: Fields stored only at the integrated states.
SPARSE_FIELDS = tuple(f.name for f in RESULT_FIELDS if f.name not in REQUIRED_FIELDS)


def _append(dataset, values) -> None:
    start = dataset.shape[0]
    dataset.resize((start + len(values),) + dataset.shape[1:])
    dataset[start:] = values


class RefinedStore(ResultStore):
    """The result file ``path`` and its journal for one boundary-adaptive sweep."""

    #: The closed-form regions as :meth:`write_closed_forms` wrote them, by name.
    _regions: dict | None = None

    def prepare(self, *, force: bool, resume: bool) -> bool:
        """Refuse, or start the journal; a resume keeps the journal and rebuilds the file
        (returns True whenever a file is to be created)."""
        path, journal = self.path, self.journal
        if resume and journal.exists():
            if journal.fingerprint() != self.fingerprint:
                raise self._refusal(journal.fingerprint())
            return True
        if resume and path.exists():
            stored, _ = self._stored_fingerprint()
            if stored is not None and stored != self.fingerprint:
                raise self._refusal(stored)
        elif path.exists() and not force:
            raise self._exists()
        self._start_journal()
        return True

    def write_closed_forms(self) -> None:
        """Every closed form, one HDF5 chunk of the file at a time (about ``LARGE_CHUNK``
        states), computed and compressed on every core (:func:`write_whole_chunks`): each
        chunk is compressed once, none is read back to be completed, and the states are
        the grid's axes broadcast, never a list (a 16 M-state grid in under a second)."""
        config = self.config
        grid, foot = config.grid, config.settings.foot
        self._ensure_space("writing the closed forms to", 16 * grid.size)
        with self._io("writing the closed forms to"):
            f = self._file
            group = f[CLOSED_FORM_GROUP]
            # The regions the checks compare with are kept as they are written: reading
            # them back decompressed the file's chunks again (0.27 s on 4001^2, two laws).
            wanted = self._paired_regions() if config.refine.closed_form_check else ()
            regions = {paired: np.empty(grid.shape, bool) for paired in wanted}

            def values_of(box):
                values = closed_form_block(grid, box, config.g, config.z_final, foot)
                for paired, region in regions.items():
                    region[box] = values[paired]  # the boxes are disjoint: one thread each
                return values

            write_whole_chunks(
                {form.name: group[form.name] for form in stored_closed_forms(foot)}, values_of
            )
            f[PROGRESS_GROUP][CLOSED_FORM_GROUP][...] = 1
            f.flush()
        self._regions = regions

    def _paired_regions(self) -> set:
        """The closed-form regions the controllers are compared with."""
        return {p for p in (self._paired(name) for name in self.names) if p is not None}

    def _paired(self, name: str) -> str | None:
        """The name of the closed-form region controller ``name`` is compared with, or
        None."""
        with self._io("reading the closed forms of"):
            paired = self._file[name].attrs.get("closed_form", "")
        paired = paired.decode() if isinstance(paired, bytes) else str(paired)
        return paired if paired and CLOSED_FORMS[paired].kind == REGION else None

    def paired_region(self, name: str) -> np.ndarray | None:
        """The closed-form region controller ``name`` is compared with, as written by
        :meth:`write_closed_forms` (bool, the grid's shape; the array kept then, shared by the
        controllers compared with it: read it, do not change it), or None (no region)."""
        paired = self._paired(name)
        if paired is None:
            return None
        if self._regions is not None and paired in self._regions:
            return self._regions[paired]
        with self._io("reading the closed forms of"):
            return self._file[CLOSED_FORM_GROUP][paired][...].astype(bool)

    def journal_chunk(self, name: str, chunk, arrays: dict, seconds: float) -> None:
        """Keep one finished chunk of a round in the journal, with its indices."""
        num_bytes = sum(np.asarray(values).nbytes for values in arrays.values())
        self._ensure_space("writing the journal of", 2 * num_bytes)
        with self._io("writing the journal of", self.journal.path):
            entry = {**arrays, "_indices": chunk.indices, "_seconds": np.float64(seconds)}
            self.journal.record(name, chunk, entry)

    def journaled_chunk(self, name: str, chunk) -> tuple[dict, float] | None:
        """The arrays and seconds of a chunk the journal holds for exactly these indices,
        or None."""
        if not self.journal.has(name, chunk):
            return None
        arrays = self.journal.load(name, chunk)
        indices = arrays.pop("_indices")
        seconds = float(arrays.pop("_seconds"))
        if not np.array_equal(indices, chunk.indices):
            return None  # another sweep's entry under the same name: compute it again
        return arrays, seconds

    def write_round(self, name: str, round_number: int, phase: str, indices, arrays, seconds):
        """Append one controller's round: the fields of its states (sorted ``indices``)
        and a row of the round table."""
        num_bytes = sum(np.asarray(values).nbytes for values in arrays.values())
        self._ensure_space("writing", 2 * num_bytes)
        with self._io("writing"):
            # The datasets stay open from round to round: closing one compresses its
            # partly filled last chunk (0.9 s of fig6_fine's 1.4 s of writes when each
            # round opened them anew).
            group = f"{name}/{INTEGRATED_GROUP}"
            _append(self._dataset(f"{group}/index"), np.asarray(indices, np.int64))
            for field in (*REQUIRED_FIELDS, *SPARSE_FIELDS):
                _append(self._dataset(f"{group}/{field}"), arrays[field])
            table = f"{PROGRESS_GROUP}/{REFINE_GROUP}/{name}"
            row = [round_number, REFINE_PHASES.index(phase), len(indices), seconds]
            _append(self._dataset(f"{table}/rounds"), np.array([row], np.float64))
            self._flush_now_and_then()

    def write_audit(self, name: str, audit_round: int, sample: int, mismatches: dict):
        """Append an audit round's sample size and its mismatches by outcome pair."""
        with self._io("writing"):
            table = self._file[PROGRESS_GROUP][REFINE_GROUP][name]
            _append(table["audit"], np.array([[audit_round, sample]], np.int64))
            rows = [[audit_round, a, b, n] for (a, b), n in sorted(mismatches.items())]
            if rows:
                _append(table["audit_mismatches"], np.array(rows, np.int64))

    def finish_refined(self, refinements: dict) -> bool:
        """Write the dense outcome, balanced and simulated arrays of every controller,
        mark every chunk done and the file complete, with the audit's summary per
        controller (group attributes ``refine_integrated``, ``refine_audit``)."""
        with self._io("finishing"):
            f = self._file
            summaries = {}
            for name, refinement in refinements.items():
                outcome = refinement.final_outcome()
                integrated = refinement.outcome >= 0
                dense = {
                    "outcome": outcome,
                    "balanced": outcome == Outcome.BALANCED,
                    SIMULATED: integrated,
                }
                write_whole_chunks(
                    {field: f[name][field] for field in dense},
                    lambda box, dense=dense: {field: a[box] for field, a in dense.items()},
                )
                f[PROGRESS_GROUP][name][...] = 1
                summaries[name] = {
                    "refine_integrated": int(integrated.sum()),
                    "refine_audit": _audit_summary(refinement),
                }
            self._file, self._datasets = None, {}
            f.close()
            with h5py.File(self.path, "r+") as g:
                for name, attrs in summaries.items():
                    g[name].attrs.update(attrs)
                g.attrs["complete"] = True
        return True


def _audit_summary(refinement) -> str:
    """``"clean"`` (the last audit round found no mismatch), ``"rounds exhausted"`` (it
    still found some) or ``"none"`` (no audit ran), with the counts as JSON."""
    audits = refinement.audits
    if not audits:
        verdict = "none"
    else:
        verdict = "clean" if refinement.audit_clean else "rounds exhausted"
    rounds = [
        {
            "sample": a["sample"],
            "mismatches": {
                f"{Outcome(p).name}->{Outcome(q).name}": n for (p, q), n in a["mismatches"].items()
            },
        }
        for a in audits
    ]
    return json.dumps({"verdict": verdict, "rounds": rounds})
