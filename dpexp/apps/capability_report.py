"""The words of a capability study: the plot's title and ``capability.md`` (the settings, a summary per
law, and the laws side by side per direction), all read from the capability table and the study's
config."""

from __future__ import annotations

import pandas as pd

from dpexp.apps.capability_points import transient_of


def _setup(plain: dict) -> str:
    act = plain["actuators"]
    scale = act.get("thrust_scale", 1.0)
    extra = f" x{scale:g}" if scale != 1.0 else ""
    failed = f", failed {act['failed']}" if act.get("failed") else ""
    obs = plain.get("observer", {}).get("name", "none")
    return f"ship {plain['ship']['name']}, actuators {act['name']}{extra}{failed}, observer {obs}"


def title(plain: dict) -> str:
    """The plot's title: ship, actuators, criteria and runs."""
    cap = plain["capability"]
    return (f"DP capability: {_setup(plain)}\nheld: excursion ≤ {cap['max_excursion']:g} m, heading "
            f"≤ {cap['max_heading']:g} deg after {transient_of(cap):g} s; {cap['seeds']} seed(s) x "
            f"{cap['duration']:g} s; static: {cap['dynamic_factor']:g} x mean loads")


def _cell(row: pd.Series, level: str) -> str:
    speed, bf = row[f"{level}_wind_speed"], row[f"{level}_beaufort"]
    mark = "*" if level == "dynamic" and row["dynamic_at_static"] else ""
    return f"BF {bf} ({speed:.1f} m/s){mark}"


def _summary(table: pd.DataFrame) -> list[str]:
    lines = []
    for law, rows in table.groupby("law", sort=False):
        worst = rows.loc[rows["dynamic_wind_speed"].idxmin()]
        at, v = int(rows["dynamic_at_static"].sum()), rows["dynamic_wind_speed"]
        lines.append(f"- **{law}**: dynamic {v.min():.1f} to {v.max():.1f} m/s (mean {v.mean():.1f}),"
                     f" lowest from {worst['direction']:g} deg (BF {worst['dynamic_beaufort']}); static "
                     f"{rows['static_wind_speed'].min():.1f} to {rows['static_wind_speed'].max():.1f} m/s; "
                     f"held at the static level in {at} of {len(rows)} directions")
    laws = list(dict.fromkeys(table["law"]))
    if len(laws) > 1:
        wide = table.pivot(index="direction", columns="law", values="dynamic_wind_speed")[laws]
        best = wide.idxmax(axis=1)[wide.nunique(axis=1) > 1]
        wins = ", ".join(f"{law} in {int((best == law).sum())}" for law in laws)
        lines.append(f"- higher dynamic limit: {wins} directions (equal in {len(wide) - len(best)})")
    return lines


def _side_by_side(table: pd.DataFrame) -> list[str]:
    laws = list(dict.fromkeys(table["law"]))
    head = "| direction (deg) | static | " + " | ".join(f"{law}: dynamic" for law in laws) + " |"
    lines = [head, "|" + "---|" * (2 + len(laws))]
    first = table[table["law"] == laws[0]].set_index("direction")
    for d, row in first.iterrows():
        cells = [_cell(table[(table["law"] == law) & (table["direction"] == d)].iloc[0], "dynamic")
                 for law in laws]
        lines.append(f"| {d:g} | {_cell(row, 'static')} | " + " | ".join(cells) + " |")
    return lines


def markdown(table: pd.DataFrame, plain: dict, stats, wall: float) -> str:
    """capability.md: settings, summary, the side-by-side table and how it was made."""
    cap = plain["capability"]
    statics = table.groupby("law", sort=False)["static_wind_speed"].apply(tuple)
    same = len(set(statics)) == 1
    lines = ["# DP capability", "", title(plain).replace("\n", "; "), "",
             f"Scale {cap['levels']}; wind, waves and current collinear, coming from the direction (0 deg "
             f"head-on, 90 deg from starboard). Static: the thrusters balance {cap['dynamic_factor']:g} x "
             "the mean loads. Dynamic: time-domain runs of the whole loop "
             f"({'slowly varying Newman' if cap['drift'] == 'newman' else 'mean'} wave drift), bisected "
             f"to {cap['tol']:g} levels below the static limit; a level is held when every seed holds.",
             "", "## Summary", "", *_summary(table), "", "## Per direction", "",
             "Limiting Beaufort number and wind speed; * = held at the static level (the dynamic limit "
             "is then reported as the static one)." + ("" if same else " Static: the first law's."), "",
             *_side_by_side(table), "",
             f"{stats.ran} runs integrated, {stats.reused} taken from results.csv, {stats.rounds} "
             f"bisection rounds, {wall:.1f} s. Table: capability.csv (one row per law and direction).", ""]
    return "\n".join(lines)
