"""Runs MSRL's own ``mag_manip`` tests (``ethz-msrl/Tesla_core_public`` at commit
5ef021b0f4c0b91d1d8f3aedf353fe24bf793e84, ``mag_control/mag_manip/nosetests/``, BSD
licence in each file's header) against ``emns.mag_manip``. The two test files here are
theirs with only the imports changed (``from mag_manip import mag_manip`` → ``from emns
import mag_manip``, ``from mag_manip.mag_manip import`` → ``from emns.mag_manip import``).

What they need besides and that is not installed here is stood in for, below: ROS's
``rospkg`` (they find their calibration through ``RosPack().get_path("mag_manip")``; here
that folder holds ``test/OctoMag_Calibration.yaml``, the same file as
``calibrations/msrl/OctoMag_Calibration.yaml``) and ``nose.tools.raises`` (nose does not run
on Python ≥ 3.10).

Tests of models emns does not have (the saturation and NLS models) are marked: those that
import them fail with ImportError and are expected to (strict xfail, so a pass would be
noticed); ``test_backward_model_mpem_L2_saturation_toohigh`` is skipped, because under its
``@raises(Exception)`` the ImportError would count as a pass and prove nothing.
"""

from __future__ import annotations

import functools
import shutil
import sys
import tempfile
import types
from pathlib import Path
from typing import Any, Callable

import pytest

ROOT = Path(__file__).resolve().parents[3]
_PKG = Path(tempfile.mkdtemp(prefix="emns-mag-manip-pkg-"))
(_PKG / "test").mkdir()
shutil.copy(ROOT / "calibrations/msrl/OctoMag_Calibration.yaml", _PKG / "test")


class _RosPack:
    def get_path(self, name: str) -> str:
        assert name == "mag_manip", name
        return str(_PKG)


_rospkg = types.ModuleType("rospkg")
_rospkg.RosPack = _RosPack  # type: ignore[attr-defined]
sys.modules.setdefault("rospkg", _rospkg)


def _raises(*expected: type[BaseException]) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    def deco(f: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(f)
        def run(*a: Any, **k: Any) -> None:
            with pytest.raises(expected):
                f(*a, **k)

        return run

    return deco


_nose = types.ModuleType("nose")
_nose_tools = types.ModuleType("nose.tools")
_nose_tools.raises = _raises  # type: ignore[attr-defined]
_nose.tools = _nose_tools  # type: ignore[attr-defined]
sys.modules.setdefault("nose", _nose)
sys.modules.setdefault("nose.tools", _nose_tools)

NOT_IN_EMNS = {
    "test_forward_model_mpem_saturation": "ForwardModelSaturation/SaturationTanh: emns has no saturation models",
    "test_backward_model_nls_pair": "BackwardModelNLS: emns has no NLS backward model",
}
PROVES_NOTHING = {
    "test_backward_model_mpem_L2_saturation_toohigh": "BackwardModelSaturation is not in emns; under @raises(Exception) its ImportError would pass",
}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if item.name in NOT_IN_EMNS:
            item.add_marker(
                pytest.mark.xfail(reason=NOT_IN_EMNS[item.name], raises=ImportError, strict=True)
            )
        if item.name in PROVES_NOTHING:
            item.add_marker(pytest.mark.skip(reason=PROVES_NOTHING[item.name]))
