"""Shared by the workflow scripts: logging to the rule's log file and clean failures."""

import contextlib
import sys
import traceback


@contextlib.contextmanager
def rule_log(snakemake):
    """Send stderr to the rule's log (and echo errors); turn known errors into one clear line."""
    from granstat.packing import PackingError
    from granstat.io import FormatError

    log_path = snakemake.log[0] if snakemake.log else None
    log = open(log_path, "w") if log_path else sys.stderr
    old = sys.stderr
    sys.stderr = log
    try:
        yield log
    except (PackingError, FormatError, ValueError, KeyError) as exc:
        msg = f"granstat [{snakemake.rule}]: {exc}"
        print(msg, file=log, flush=True)
        print(msg, file=old, flush=True)
        sys.stderr = old
        raise SystemExit(1) from None
    except BaseException:
        traceback.print_exc(file=log)
        raise
    finally:
        sys.stderr = old
        if log_path:
            log.close()
