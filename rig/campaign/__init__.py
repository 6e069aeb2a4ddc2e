"""Campaign runner: resumable, atomic, with progress, on local cores or a Dask cluster.

Public API::

    from tmpd.rig.campaign import register_task, run_campaign, load_campaign, plan

A task kind is registered with :func:`register_task` (see
:mod:`rig.campaign.tasks`); a campaign file (:mod:`rig.campaign.spec`) names
it; :func:`run_campaign` runs or resumes it (:mod:`rig.campaign.runner`).
"""
from __future__ import annotations

from .runner import run_campaign
from .spec import load_campaign, plan
from .tasks import TaskKind, TaskRef, check_keys, register_task, registered

__all__ = ["TaskKind", "TaskRef", "check_keys", "register_task", "registered",
           "load_campaign", "plan", "run_campaign"]
