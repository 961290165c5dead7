"""The text the command line prints for people: tables, gradient-check summaries and the
evaluation report. (`evaluate --json` prints the report dict itself.)"""


def format_table(header, rows):
    """Left-aligned columns separated by two spaces, a dashed rule under the header."""
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    line = "  ".join("{:<%d}" % w for w in widths)
    out = [line.format(*header), line.format(*("-" * w for w in widths))]
    out.extend(line.format(*map(str, r)) for r in rows)
    return "\n".join(l.rstrip() for l in out)


# ------------------------------------------------------------------------- gradcheck
def worst_row(results):
    """The row closest to (or furthest past) its threshold: max of error / tol."""
    return max(results, key=lambda r: r.max_rel_error / r.tol)


def case_summary(results):
    """One line for a case: how many checks, the worst relative error against its threshold."""
    w = worst_row(results)
    failed = sum(not r.passed for r in results)
    verdict = "pass" if not failed else f"FAIL ({failed} of {len(results)})"
    return (f"{len(results):>3} checks, worst relative error {w.max_rel_error:.1e} ({w.name}), "
            f"threshold {w.tol:.0e}: {verdict}")


def case_rows(results):
    rows = [(r.name, f"{r.max_rel_error:.2e}", f"{r.tol:.0e}", "pass" if r.passed else "FAIL")
            for r in results]
    return format_table(("parameter or input", "max rel error", "threshold", "result"), rows)


# ------------------------------------------------------------------------- evaluate
def _num(v, digits=3):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    return f"{v:.{digits}f}"


# Per-layer fields of the report with their meaning (other per-layer fields print by name).
LAYER_FIELDS = {
    "boundary_alignment": "share of won episodes whose z departs most from its median "
                          "within 1 step of the pickup",
    "boundary_prf.precision": "share of the steps with z > 0.5 that mark a pickup (1 step)",
    "boundary_prf.recall": "share of the pickups marked by z > 0.5 within 1 step",
    "boundary_prf.f1": "F1 of that precision and recall",
    "firing_rates.pickup": "fires (z > 0.5) within 1 step of the pickup",
    "firing_rates.edge_turn": "fires within 1 step of a turn at the track's end",
    "firing_rates.base_pass": "fires within 1 step of passing the base",
    "firing_rates.elsewhere": "fires on the other steps",
    "indicators.mean": "mean of z over all steps",
    "indicators.frac_above_half": "share of all steps with z > 0.5",
}
HIDDEN_SUBFIELDS = {"tp", "fp", "fn", "std", "min", "max"}


def _layer_rows(report, n_layers):
    """(name, [value per layer], meaning) for every per-layer list of the report, in order."""
    rows = []
    for key, value in report.items():
        if not (isinstance(value, list) and len(value) == n_layers and n_layers):
            continue
        if any(isinstance(v, dict) for v in value) and all(isinstance(v, dict) or v is None
                                                           for v in value):
            subs = [k for v in value if v for k in v]
            for sub in dict.fromkeys(subs):
                if sub in HIDDEN_SUBFIELDS:
                    continue
                name = f"{key}.{sub}"
                rows.append((name, [None if v is None else v.get(sub) for v in value],
                             LAYER_FIELDS.get(name, "")))
        elif all(v is None or isinstance(v, (int, float)) for v in value):
            rows.append((key, value, LAYER_FIELDS.get(key, "")))
    return rows


def evaluation_text(report, step_cap):
    """The evaluation report as a short table: rounded, each number explained, and a note on
    the episodes that ran to the step cap (every episode that does not deliver does)."""
    n = report["episodes"]
    no_packet = report.get("no_packet", False)
    head = (f"Greedy evaluation of the {report.get('arch', '?')} agent on {n} episodes of "
            f"length {report.get('length')} (evaluation seed {report.get('seed')}"
            f"{'; no packet on the track' if no_packet else ''})")
    rows = []
    if not no_packet:
        rows.append(("success rate", _num(report["success_rate"]),
                     "share of episodes that delivered the packet"))
    rows.append(("mean steps", _num(report["mean_steps"], 1),
                 f"steps per episode; the step cap is {step_cap}"))
    for name, what in (("oracle", "shortest possible"), ("scripted", "scripted policy's")):
        ratio = report.get(f"mean_ratio_to_{name}")
        if ratio is not None:
            rows.append((f"steps / {name}", _num(ratio),
                         f"mean over episodes of steps / the {what} steps "
                         f"({_num(report.get(f'mean_{name}_steps'), 1)} on average)"))
    lines = [head, "", format_table(("measure", "value", "meaning"), rows)]
    n_layers = len(report.get("indicators") or [])
    layer_rows = _layer_rows(report, n_layers)
    if layer_rows:
        header = ("per layer", *[f"layer {k + 1}" for k in range(n_layers)], "meaning")
        table = [(name, *[_num(v) for v in values], meaning)
                 for name, values, meaning in layer_rows]
        lines += ["", format_table(header, table)]
        if report.get("best_alignment_layer") is not None:
            lines.append(f"best layer on pickup alignment: layer "
                         f"{report['best_alignment_layer'] + 1}")
    unit = report.get("best_unit_alignment")
    if unit:
        lines.append(f"best single hidden unit on the same alignment: unit {unit['unit']}, "
                     f"{_num(unit['alignment'])}")
    at_cap = n if no_packet else round((1.0 - report["success_rate"]) * n)
    if at_cap:
        why = "no packet to deliver" if no_packet else "did not deliver"
        lines.append(f"note: {at_cap} of {n} episodes ({why}) ran to the step cap of "
                     f"{step_cap} steps and count {step_cap} steps each")
    lines.append("(--json prints every number unrounded)")
    return "\n".join(lines)
