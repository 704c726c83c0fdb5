"""Every text and Markdown formatter of the package; each formats a result object, nothing else.

- :mod:`.values` — one value with its unit;
- :mod:`.modes` — ``rotor-id modes`` (:class:`~rotor_id.modal.table.ModesTable`);
- :mod:`.fit` — a single-rotor fit (:class:`~rotor_id.fit.result.FitResult`);
- :mod:`.calibration` — a joint calibration (:class:`~rotor_id.fit.joint_result.JointResult`);
- :mod:`.diagnosis` — a diagnosis (:class:`~rotor_id.discrepancy.Diagnosis`).
"""

from .values import format_value

__all__ = ["format_value"]
