"""Warnings a user cannot miss: a plan that covers less than the user likely thinks.

``plan_warnings`` reads plan.json's own figures (``map`` and ``certificate``) and returns one
line per rule that fires; each says what to do. The plan keeps them (``Plan.warnings``,
plan.json ``warnings[]``), logs them and the CLI prints them; the exit status stays 0. A new
rule is a function of ``(map_summary, certificate)`` returning a line or None, added to
``RULES`` (``ZONE_RULES``: of plan.json ``zones`` and ``map``).

>>> cert = {"raw_fraction": 0.5, "raw_reachable_cells": 1000, "raw_unseen_cells": 500, "target": 1.0}
>>> plan_warnings({"reachable_cells": 1000, "cleanup": {}}, cert)[0][:40]
'the guards see only 0.5000 of the raw ma'
"""
from __future__ import annotations

from gridplan.maps import yaw_warning

SMALL_REGION_SHARE = 0.10
"""The start's region holds less than this fraction of the free area of its kind."""
DROPPED_TARGETS_SHARE = 0.05
"""The clean-up takes more than this fraction of the reachable free cells out of the targets."""
RAW_COVERAGE_MIN = 0.95
"""The guards see less than this fraction of the raw map's reachable free cells."""
CUT_OFF_SHARE = 0.05
"""Keepout zones cut more than this fraction of the start's free space off from it."""


def small_region(map_summary: dict, certificate: dict) -> str | None:
    region = map_summary.get("region")
    if not region or region["share"] >= SMALL_REGION_SHARE:
        return None
    of = "inside buildings (interior regions)" if region["kind"] == "interior" else "of the map"
    return (f"the start's region ({region['kind']} {region['index']} of {region['count']}, "
            f"{region['area_m2']:,.1f} m2) holds only {region['share']:.2%} of the free area {of}; "
            f"{region['left_out_m2']:,.0f} m2 of free space are left out: give a start in the main area with "
            "--start X,Y ('gridplan info MAP' lists the regions and a point in each)")


def building_left_out(map_summary: dict, certificate: dict) -> str | None:
    region = map_summary.get("region")
    if not region or region["kind"] != "exterior" or region["building"] is None:
        return None
    return (f"the plan covers the exterior (free space reaching the image border) and leaves out the building, "
            f"region {region['building']}, which it cannot reach ({region['interior_left_out_m2']:,.0f} m2 inside "
            "in all): plan the building without --outside, or with --start X,Y inside it")


def dropped_targets(map_summary: dict, certificate: dict) -> str | None:
    cleanup = map_summary.get("cleanup") or {}
    dropped, reachable = cleanup.get("dropped_target_cells", 0), map_summary.get("reachable_cells", 0)
    if not reachable or dropped <= DROPPED_TARGETS_SHARE * reachable:
        return None
    return (f"the clean-up took {dropped} of the {reachable} reachable free cells ({dropped / reachable:.1%}) "
            f"out of the targets (free slivers narrower than {cleanup.get('clean_m', 0):g} m): --clean 0 "
            "keeps every reachable cell a target")


def low_raw_coverage(map_summary: dict, certificate: dict) -> str | None:
    raw = certificate.get("raw_fraction", 1.0)
    if raw >= RAW_COVERAGE_MIN:
        return None
    advice = "--clean 0 --speck 0 plans on the raw map"
    if certificate.get("target", 1.0) < 1.0:
        advice = f"--coverage 1 sees every target (now {certificate['target']:g}); " + advice
    return (f"the guards see only {raw:.4f} of the raw map's {certificate['raw_reachable_cells']} reachable "
            f"free cells ({certificate['raw_unseen_cells']} unseen, below {RAW_COVERAGE_MIN:g}): {advice}")


def keepout_cuts_off(zones: dict, map_summary: dict) -> str | None:
    """A keepout that separates a large part of the start's free space from it (those cells stop
    being targets, like a closed room)."""
    cut, reachable = zones.get("cut_off_cells", 0), map_summary.get("reachable_cells", 0)
    if not cut or cut <= CUT_OFF_SHARE * (cut + reachable):
        return None
    return (f"the keepout zones cut {cut} free cells ({zones['cut_off_m2']:,.1f} m2, {cut / (cut + reachable):.1%} of "
            f"the start's free space) off from the start: they are not inspected; check the zone files "
            "(a keepout across the only door?) or start a second plan inside the cut-off part")


def map_yaw(map_summary: dict, certificate: dict) -> str | None:
    """A map YAML whose origin has a yaw: stored, not applied (``gridplan.maps.yaw_warning``)."""
    return yaw_warning(map_summary["yaw_rad"]) if map_summary.get("yaw_rad") else None


RULES = (small_region, building_left_out, dropped_targets, low_raw_coverage, map_yaw)
ZONE_RULES = (keepout_cuts_off,)


def plan_warnings(map_summary: dict, certificate: dict, zones: dict | None = None) -> tuple[str, ...]:
    """The lines of the rules in ``RULES`` that fire on a plan's ``map`` and ``certificate``, and
    with plan.json ``zones`` those of ``ZONE_RULES`` (functions of ``(zones, map_summary)``)."""
    lines = [rule(map_summary, certificate) for rule in RULES]
    lines += [rule(zones, map_summary) for rule in ZONE_RULES] if zones else []
    return tuple(line for line in lines if line is not None)
