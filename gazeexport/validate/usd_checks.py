"""USD checks: OpenUSD's validators (``pxr.UsdValidation``, what ``usdchecker`` runs), the
``usdchecker`` binary where one is on the PATH, and our own checks of the gaze animation.

Ours: stage metadata an engine needs (defaultPrim, upAxis Y, metersPerUnit 1,
timeCodesPerSecond = framesPerSecond, start/end time codes), a Skeleton whose
``skel:animationSource`` is a SkelAnimation with rotation or blend-shape time samples, and
``skel:blendShapes`` / ``skel:blendShapeTargets`` of equal length on every bound mesh, and
finite time samples everywhere (a NaN key breaks every engine's playback).

A broken file never stops the report: each checker runs in its own guard, and what stops one
is one error finding.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
from pxr import Gf, Tf, Usd, UsdGeom, UsdSkel, UsdValidation

from gazeexport.core.files import shown
from gazeexport.formats.usd import tf_reason
from gazeexport.formats.usd_files import check_composed, open_layers

from .report import FileReport

SOURCE = "gazeexport USD checks"
_SEVERITY = {UsdValidation.ValidationErrorType.Error: "error", UsdValidation.ValidationErrorType.Warn: "warning"}


def check(path: Path, report: FileReport, character: Path | None = None) -> None:
    """Add the findings of all USD checkers for one .usda/.usdc/.usdz file; InputError when it or a
    file it reaches breaks the rule of ``formats.usd_files`` (checked before OpenUSD opens any:
    inside its folder, or ``character``'s, regular files within MAX_ASSET_FILE_BYTES, layers nested
    within MAX_USD_NESTING), or its prims nest too deep once composed."""
    hint = "" if character is not None else " (a layer over a character elsewhere: name the character with --character)"
    layers = open_layers(path, "USD file", character, hint)  # held while the stage composes: no layer is read twice
    try:
        stage = Usd.Stage.Open(str(path))
    except Tf.ErrorException as error:
        report.add("error", SOURCE, f"OpenUSD cannot open the file: {tf_reason(error)}")
        return
    finally:
        del layers
    if stage is None:
        report.add("error", SOURCE, "OpenUSD cannot open the file")
        return
    check_composed(stage, shown(path))
    for name, checker, argument in (
        ("OpenUSD validators", _openusd_validators, stage),
        ("usdchecker", _usdchecker, path),
        (SOURCE, _our_checks, stage),
        (f"{SOURCE} (time samples)", _finite_samples, stage),
    ):
        try:
            checker(argument, report)
        except Exception as error:  # noqa: BLE001 - a broken file must not end the report: one finding instead
            reason = tf_reason(error) if isinstance(error, Tf.ErrorException) else str(error).strip().split("\n")[0]
            report.add("error", name, f"stopped on this file: {reason or type(error).__name__}")


def _openusd_validators(stage: Usd.Stage, report: FileReport) -> None:
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    source = "OpenUSD validators"
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    findings = [e for e in errors if not e.HasNoError()]
    report.checkers.append(f"{source} ({len(validators)} validators): {len(findings)} findings")
    for error in findings:
        report.add(_SEVERITY.get(error.GetType(), "info"), source, f"{error.GetName()}: {error.GetMessage()}")


def _usdchecker(path: Path, report: FileReport) -> None:
    usdchecker = shutil.which("usdchecker")
    if usdchecker is None:
        return
    result = subprocess.run([usdchecker, str(path)], capture_output=True, text=True, timeout=600)
    report.checkers.append(f"usdchecker: exit status {result.returncode}")
    if result.returncode != 0:
        report.add("error", "usdchecker", " ".join((result.stdout + result.stderr).split())[-500:])


def _our_checks(stage: Usd.Stage, report: FileReport) -> None:
    add = lambda severity, message: report.add(severity, SOURCE, message)  # noqa: E731
    if not stage.GetDefaultPrim():
        add("error", "no defaultPrim: a reference to the file composes nothing")
    if UsdGeom.GetStageUpAxis(stage) != UsdGeom.Tokens.y or UsdGeom.GetStageMetersPerUnit(stage) != 1.0:
        add(
            "info",
            f"upAxis {UsdGeom.GetStageUpAxis(stage)}, metersPerUnit {UsdGeom.GetStageMetersPerUnit(stage):g} (a "
            "layer over a character keeps the character's)",
        )
    if stage.GetTimeCodesPerSecond() != stage.GetFramesPerSecond():
        add("warning", "timeCodesPerSecond differs from framesPerSecond")
    if not (stage.HasAuthoredMetadata("startTimeCode") and stage.HasAuthoredMetadata("endTimeCode")):
        add("warning", "start and end time codes are not set")
    animations = []
    for prim in stage.TraverseAll():  # overs too: an animation-only layer binds through one
        if prim.HasAPI(UsdSkel.BindingAPI):
            binding = UsdSkel.BindingAPI(prim)
            animations += [stage.GetPrimAtPath(target) for target in binding.GetAnimationSourceRel().GetTargets()]
            shapes = binding.GetBlendShapesAttr().Get() or []
            targets = binding.GetBlendShapeTargetsRel().GetTargets()
            if len(shapes) != len(targets):
                add(
                    "error",
                    f"{prim.GetPath()}: {len(shapes)} skel:blendShapes but {len(targets)} skel:blendShapeTargets",
                )
    animated = []
    for prim in animations:
        animation = UsdSkel.Animation(prim)
        if not animation:
            add("error", f"skel:animationSource {prim.GetPath()} is not a SkelAnimation")
            continue
        rotations = animation.GetRotationsAttr().GetNumTimeSamples()
        weights = animation.GetBlendShapeWeightsAttr().GetNumTimeSamples()
        animated.append(
            f"{prim.GetPath()}: {rotations} rotation samples of {list(animation.GetJointsAttr().Get() or [])}, "
            f"{weights} blend-shape weight samples of {len(animation.GetBlendShapesAttr().Get() or [])} shapes"
        )
    if not animated:
        add("error", "no prim binds a SkelAnimation (skel:animationSource)")
    report.checkers.append(f"{SOURCE}: {'; '.join(animated) or 'no animation'}")


def _numbers(value) -> np.ndarray | None:
    """A time sample's value as floats (None for values that are not numbers: tokens, strings, paths)."""
    if isinstance(value, (Gf.Quatf, Gf.Quatd, Gf.Quath)):
        return np.array([value.GetReal(), *value.GetImaginary()], float)
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None


def _finite_samples(stage: Usd.Stage, report: FileReport) -> None:
    """One error per attribute with a NaN or infinite time sample (or time code), naming the first."""
    checked, found = 0, 0
    for prim in stage.TraverseAll():
        for attribute in prim.GetAttributes():
            times = attribute.GetTimeSamples()
            checked += len(times)
            bad = []
            for time in times:
                values = _numbers(attribute.Get(time))
                if not np.isfinite(time) or (values is not None and not np.isfinite(values).all()):
                    bad.append(time)
            if bad:
                found += 1
                report.add(
                    "error",
                    SOURCE,
                    f"{attribute.GetPath()}: {len(bad)} of {len(times)} time samples are not finite (NaN or "
                    f"infinity), the first at time code {bad[0]:g}",
                )
    report.checkers.append(f"{SOURCE} (time samples): {checked} checked, {found} attributes with non-finite ones")
