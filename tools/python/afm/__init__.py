"""libafm for Python: AFM force curves of any format libafm reads, their pull-off analysis
and pull-off campaigns, with the same results and keys as the `afm` command's JSON.

    import afm
    curve = next(afm.open("data/samples/silica-sample.csv"))
    print(afm.pulloff(curve).to_dict()["pulloff_force_N"])
"""

from ._afm import (  # noqa: F401
    Campaign,
    Curve,
    CurveIterator,
    Error,
    MissingMetadata,
    ParseError,
    PulloffResult,
    Segment,
    UnsupportedFormat,
    analyze_campaign,
    open,
    pulloff,
)

__all__ = [
    "Campaign", "Curve", "CurveIterator", "Error", "MissingMetadata", "ParseError", "PulloffResult",
    "Segment", "UnsupportedFormat", "analyze_campaign", "open", "pulloff", "to_dataframe",
]


def to_dataframe(results):
    """A pandas DataFrame with one row per result (PulloffResult, or the curves of a
    Campaign), columns as in to_dict(). Needs pandas (an optional dependency)."""
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise ImportError("afm.to_dataframe needs pandas (Debian: python3-pandas)") from e
    if isinstance(results, Campaign):
        rows = results.to_dict()["curves"]
    else:
        rows = [r.to_dict() for r in results]
    return pandas.DataFrame(rows)
