"""Reading a glass augment run's log.txt, shared by the sweep scripts (sweep_chains.sh,
sweep_tentacle.sh)."""
import re


def seconds(d):
    """Seconds of a duration as glass's FormatDuration writes it: 1.4s, 5m34s, 1h02m."""
    h, m, s = re.fullmatch(r"(?:(\d+)h)?(?:(\d+)m)?(?:([\d.]+)s)?", d).groups()
    return 3600 * int(h or 0) + 60 * int(m or 0) + float(s or 0)


def wall_seconds(log):
    """The run's wall time from its log text: every invocation's "done: …, T this invocation"
    summed (a resumed run's parts; a finished run's resume adds about a second)."""
    return sum(seconds(d) for d in re.findall(r"^done: .*, (\S+) this invocation", log, re.M))
