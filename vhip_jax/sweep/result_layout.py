"""The layout of a sweep's HDF5 result file (a contract: other tools and users' scripts
read it), written by :mod:`.result_file_writer` and read by :mod:`.result_reader`.

Layout:
- root datasets ``x0``, ``z0``, ``xd0``, ``zd0``: 1-D increasing dimension scales with
  ``units`` and ``long_name``;
- one group per controller (``/orbital_energy``, ...; a plug-in's group is its ``name``)
  holding one dataset per result field (``vhip_jax.core.result_fields.RESULT_FIELDS``: ``outcome``
  as int8 with ``flag_values``/``flag_meanings``, ``balanced``, ``min_u``, ...), each of
  shape ``(len(x0), len(z0), len(xd0), len(zd0))`` with the four scales attached and
  ``units``, ``long_name`` and the fill value of states not computed yet; group attributes
  ``description``, ``reference`` (built-in name or plug-in import path), ``options``
  (JSON), ``closed_form`` (the closed form the map is compared with, ``""`` for none) and
  ``may_pull``, so that a reader never imports a plug-in;
- ``/closed_form/<name>``: every registered closed form
  (``vhip_jax.closed_forms.CLOSED_FORMS``) with ``kind``, ``equation`` and ``description``;
- ``/sweep_progress/<controller>``: one uint8 per chunk, 1 once that chunk is written, and
  ``/sweep_progress/seconds/<controller>``: the compute time of each chunk [s];
- root attributes: ``controllers`` (group names), ``config`` (the TOML text),
  ``resolved_config`` (the fingerprint, JSON), ``vhip_jax_version``, ``format_version``
  (:data:`FORMAT_VERSION`; absent from files written before it), ``complete`` and those
  of the settings (:func:`vhip_jax.sweep.settings_table.file_attributes`: ``g``,
  ``z_final``, ``allow_pulling``, the solver settings, ``tolerance_*``, ``limits`` (JSON) and
  ``limits_description``, ``chunk_size``, ``lanes_per_device``, and where they apply
  ``refine`` and ``foot_heel``/``foot_toe``).

A boundary-adaptive sweep (``[refine]``, root attribute ``refine``) stores per controller
only dense ``outcome``, ``balanced`` and ``simulated`` (1 integrated, 0 inferred), and in
``/<controller>/integrated`` the C-order flat ``index`` of each integrated state and one
1-D dataset per other field; ``/sweep_progress/refine/<controller>`` holds its ``rounds``,
``audit`` and ``audit_mismatches`` tables, the group attributes ``refine_integrated`` and
``refine_audit`` (JSON) its summary. :func:`vhip_jax.sweep.result_reader.read_result_file`
reads both layouts alike, each array when first asked for: the fields of a refined file as
dense arrays, NaN (an integer field: its fill value) at the inferred states.
"""

#: The version of this layout, root attribute ``format_version``: raised whenever a change
#: would mislead an older reader, which then refuses the file instead of misreading it.
FORMAT_VERSION = 1
CLOSED_FORM_GROUP = "closed_form"
PROGRESS_GROUP = "sweep_progress"
SECONDS_GROUP = "seconds"  # inside PROGRESS_GROUP: compute time of each chunk [s]
#: Fields every controller group must have to be read at all.
REQUIRED_FIELDS = ("outcome", "balanced")
#: Of a boundary-adaptive sweep: the subgroup of a controller holding the fields of the
#: integrated states only (``index``: their C-order flat grid index, then one 1-D dataset
#: per field), and the dense mask of the integrated states.
INTEGRATED_GROUP = "integrated"
SIMULATED = "simulated"
#: Inside PROGRESS_GROUP: a refinement's bookkeeping, one subgroup per controller.
REFINE_GROUP = "refine"
#: The phases of a refinement's rounds, by code (``rounds`` column 1).
REFINE_PHASES = (
    "lattice",
    "refine",
    "faces",
    "audit",
    "audit refine",
    "closed form",
    "closed form refine",
    "mirror",
    "errors",
)
#: Elements per HDF5 chunk of the dense int8 arrays of a boundary-adaptive sweep (written
#: whole at the end, read whole).
LARGE_CHUNK = 1 << 20
