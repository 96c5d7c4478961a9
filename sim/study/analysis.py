"""``study analyze``: the paper's analysis (section V) of an exported CSV.

Participants with ``attention_ok = 0`` are left out first, and the report names them.
Then, for understanding and for satisfaction:

* Shapiro-Wilk's W and p over every rating (both explanation types), the paper's
  normality check (``scipy.stats.shapiro``);
* Friedman's test between the two explanation types, each block one (participant,
  instance) with both ratings. Within a block the ratings are ranked (ties share the mean
  rank); with ``n`` blocks, ``k`` treatments and rank sums ``R_j``::

      Q = [12 / (n k (k + 1)) * sum_j R_j^2 - 3 n (k + 1)] / C,
      C = 1 - sum_blocks sum_ties (t^3 - t) / (n k (k^2 - 1)),

  where ``t`` is the size of each group of tied ratings in a block (the usual tie
  correction); Q is chi-square with k - 1 degrees of freedom under the null hypothesis.
  For k = 2 a tied block contributes t = 2 and the formula reduces to the sign test's
  ``(n_plus - n_minus)^2 / (n_plus + n_minus)`` over the untied blocks.
  ``scipy.stats.friedmanchisquare`` needs three treatments, so ``friedman`` computes it
  (and agrees with scipy for k >= 3, which the tests check);

Pearson's chi-square against a 50/50 split (``scipy.stats.chisquare``), for the
per-instance choices and for the overall choices: ``chi2 = sum (O - E)^2 / E``, one degree
of freedom; the paper's 451 of 792 gives 15.278 and 81 of 88 gives 62.23. The update
breakdown counts each participant's confirmed updates over all instances.
"""

from __future__ import annotations

import csv
import math
from collections import Counter
from pathlib import Path

import numpy as np
from navexplain.planning import NavexplainError
from scipy import stats

__all__ = ["analyze_csv", "analyze_rows", "choice_test", "friedman", "report_text",
           "write_plots"]

TYPES = ("personalized", "basic")
MEASURES = ("understanding", "satisfaction")
_REQUIRED = ("participant", "instance", "explanation", "understanding", "satisfaction",
             "preferred", "updates", "overall_preferred", "attention_ok")


def friedman(table: np.ndarray) -> tuple[float | None, float | None]:
    """Friedman's Q with the tie correction and its chi-square p-value (k - 1 dof).

    Args:
        table: ``(n blocks, k treatments)`` ratings.

    Returns:
        (Q, p); (None, None) when every block is tied throughout (Q is 0/0).

    Example:
        >>> q, p = friedman(np.array([[5, 3], [4, 4], [4, 2], [2, 3]]))
        >>> round(q, 4), round(p, 4)
        (0.3333, 0.5637)
    """
    table = np.asarray(table, dtype=float)
    n, k = table.shape
    ranks = stats.rankdata(table, axis=1)
    rank_sums = ranks.sum(axis=0)
    ties = 0.0
    for row in table:
        _, counts = np.unique(row, return_counts=True)
        ties += float(np.sum(counts.astype(float) ** 3 - counts))
    correction = 1.0 - ties / (n * k * (k * k - 1))
    if n == 0 or correction <= 0.0:
        return None, None
    q = (12.0 / (n * k * (k + 1)) * float(np.sum(rank_sums ** 2)) - 3.0 * n * (k + 1))
    q /= correction
    return q, float(stats.chi2.sf(q, k - 1))


def choice_test(chosen: int, total: int) -> dict:
    """Pearson's chi-square of ``chosen`` of ``total`` against a 50/50 split.

    Example:
        >>> round(choice_test(451, 792)["chi2"], 3), round(choice_test(81, 88)["chi2"], 2)
        (15.278, 62.23)
    """
    if total == 0:
        return {"chi2": None, "p_value": None, "personalized_share": None, "personalized": 0,
                "n": 0}
    result = stats.chisquare([chosen, total - chosen])
    return {"chi2": float(result.statistic), "p_value": float(result.pvalue),
            "personalized_share": chosen / total, "personalized": chosen, "n": total}


def _read_rows(path: str | Path) -> list[dict]:
    path = Path(path)
    if not path.is_file():
        raise NavexplainError(f"no CSV file '{path}'")
    with path.open(newline="", encoding="utf-8") as handle:
        reader = csv.DictReader(handle)
        missing = [name for name in _REQUIRED if name not in (reader.fieldnames or ())]
        if missing:
            raise NavexplainError(f"{path}: missing column(s) {', '.join(missing)}; export the "
                                  "CSV with 'navexplain study export'")
        rows = list(reader)
    for line, row in enumerate(rows, 2):
        try:
            for name in (*MEASURES, "preferred", "updates", "attention_ok"):
                row[name] = int(row[name])
        except ValueError:
            raise NavexplainError(f"{path}:{line}: '{name}' must be an integer, got "
                                  f"'{row[name]}'") from None
        if row["explanation"] not in TYPES or not all(1 <= row[m] <= 5 for m in MEASURES):
            raise NavexplainError(f"{path}:{line}: explanation must be personalized or basic "
                                  "and the ratings 1 to 5")
    return rows


def analyze_csv(path: str | Path) -> dict:
    """``analyze_rows`` of the CSV at ``path``.

    Raises:
        NavexplainError: for a missing file, a missing column or a bad value (with its line).
    """
    return analyze_rows(_read_rows(path))


def analyze_rows(rows: list[dict]) -> dict:
    """The paper's tests on export rows (see the module's docstring); a JSON-ready dict."""
    excluded = sorted({row["participant"] for row in rows if row["attention_ok"] == 0})
    kept = [row for row in rows if row["attention_ok"] != 0]
    blocks: dict[tuple[str, str], dict[str, dict]] = {}
    for row in kept:
        blocks.setdefault((row["participant"], row["instance"]), {})[row["explanation"]] = row
    paired = [block for block in blocks.values() if set(block) == set(TYPES)]
    result: dict = {
        "participants": len({row["participant"] for row in kept}),
        "excluded": {"participants": excluded, "reason": "failed an attention check"},
    }
    for measure in MEASURES:
        values = [row[measure] for row in kept]
        shapiro = stats.shapiro(values) if len(values) >= 3 else None
        table = np.array([[block[kind][measure] for kind in TYPES] for block in paired],
                         dtype=float).reshape(-1, 2)
        q, p = friedman(table) if len(paired) else (None, None)
        result[measure] = {
            "shapiro_w": float(shapiro.statistic) if shapiro else None,
            "shapiro_p": float(shapiro.pvalue) if shapiro else None,
            "friedman_q": q, "friedman_p": p, "n_blocks": len(paired),
            "mean": {kind: _mean(table[:, index]) for index, kind in enumerate(TYPES)},
            "sd": {kind: _sd(table[:, index]) for index, kind in enumerate(TYPES)},
        }
    chosen = sum(block["personalized"]["preferred"] for block in paired)
    result["choice_per_instance"] = choice_test(chosen, len(paired))
    overall = {row["participant"]: row["overall_preferred"] for row in kept
               if row["overall_preferred"] in TYPES}
    result["choice_overall"] = choice_test(sum(v == "personalized" for v in overall.values()),
                                           len(overall))
    per_instance = {key: next(iter(block.values()))["updates"] for key, block in blocks.items()}
    per_participant: Counter = Counter()
    for (participant, _), count in per_instance.items():
        per_participant[participant] += count
    participants = sorted({row["participant"] for row in kept})
    counts = [per_participant[participant] for participant in participants]
    histogram = Counter(counts)
    result["updates"] = {
        "total": sum(counts),
        "never_updated": histogram.get(0, 0),
        "updated_at_least_once": sum(count > 0 for count in counts),
        "share_updated": (sum(count > 0 for count in counts) / len(counts)) if counts else None,
        "users_by_updates": {str(number): histogram[number] for number in sorted(histogram)},
        "per_participant": {participant: per_participant[participant]
                            for participant in participants},
    }
    return result


def _mean(values: np.ndarray) -> float | None:
    return float(np.mean(values)) if len(values) else None


def _sd(values: np.ndarray) -> float | None:
    return float(np.std(values, ddof=1)) if len(values) > 1 else None


def _number(value: float | None, digits: int = 3) -> str:
    return "n/a" if value is None or (isinstance(value, float) and math.isnan(value)) else (
        f"{value:.{digits}f}")


def report_text(result: dict) -> str:
    """The analysis in words, as the paper reports it."""
    excluded = result["excluded"]["participants"]
    lines = [f"{result['participants']} participants analysed; "
             + (f"{len(excluded)} excluded for failing an attention check: "
                f"{', '.join(excluded)}" if excluded else "none failed an attention check")]
    for measure in MEASURES:
        part = result[measure]
        means = ", ".join(f"{kind} {_number(part['mean'][kind], 2)} (sd "
                          f"{_number(part['sd'][kind], 2)})" for kind in TYPES)
        lines += [f"{measure}: Shapiro-Wilk W = {_number(part['shapiro_w'])}, p = "
                  f"{_number(part['shapiro_p'], 4)}; Friedman Q = {_number(part['friedman_q'])}, "
                  f"p = {_number(part['friedman_p'], 4)} over {part['n_blocks']} blocks "
                  f"(participant x instance); mean {means}"]
    for key, what in (("choice_per_instance", "per-instance choices"),
                      ("choice_overall", "overall choices")):
        part = result[key]
        share = "n/a" if part["personalized_share"] is None else (
            f"{100 * part['personalized_share']:.2f}%")
        lines.append(f"{what}: personalized {part['personalized']} of {part['n']} ({share}); "
                     f"Pearson chi2 = {_number(part['chi2'])} against 50/50, p = "
                     f"{_number(part['p_value'], 6)}")
    updates = result["updates"]
    breakdown = ", ".join(f"{users} with {number}" for number, users in
                          updates["users_by_updates"].items())
    lines.append(f"updates: {updates['total']} in all; {updates['never_updated']} participants "
                 f"never updated, {updates['updated_at_least_once']} did at least once "
                 f"(participants by number of updates: {breakdown or 'none'})")
    return "\n".join(lines) + "\n"


def write_plots(result: dict, folder: Path) -> list[Path]:
    """The paper's two figures as PNG: updates per user; mean and sd per explanation type."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    written = []
    figure, axes = plt.subplots(figsize=(5.5, 3.5), dpi=110)
    users = result["updates"]["users_by_updates"]
    axes.bar([int(number) for number in users], list(users.values()), color="#7538db")
    axes.set_xlabel("number of preference updates")
    axes.set_ylabel("number of users")
    axes.set_title("Preference updates per user")
    axes.xaxis.get_major_locator().set_params(integer=True)
    axes.yaxis.get_major_locator().set_params(integer=True)
    written.append(_save(figure, folder / "updates-per-user.png"))
    figure, axes = plt.subplots(figsize=(5.5, 3.5), dpi=110)
    width = 0.38
    for offset, (kind, colour) in enumerate(zip(TYPES, ("#2961db", "#a0a4ad"), strict=True)):
        means = [result[m]["mean"][kind] or 0.0 for m in MEASURES]
        sds = [result[m]["sd"][kind] or 0.0 for m in MEASURES]
        axes.bar(np.arange(2) + (offset - 0.5) * width, means, width, yerr=sds, capsize=4,
                 label=kind, color=colour)
    axes.set_xticks(np.arange(2), MEASURES)
    axes.set_ylim(0, 6.4)
    axes.set_yticks(range(6))
    axes.set_ylabel("rating (1-5), mean and sd")
    axes.set_title("Understanding and satisfaction by explanation type")
    axes.legend(loc="upper center", ncols=2)
    written.append(_save(figure, folder / "ratings-by-type.png"))
    return written


def _save(figure, path: Path) -> Path:
    import matplotlib.pyplot as plt

    partial = path.with_name(path.name + ".partial.png")
    figure.tight_layout()
    figure.savefig(partial)
    plt.close(figure)
    partial.replace(path)
    return path
