import re

from safeland.progress import Progress, log_line


def test_log_line_puts_the_time_before_the_message_on_stderr(capsys):
    log_line("3/55 just-land on osbs-00: 17/50")
    out, err = capsys.readouterr()
    assert out == "" and re.fullmatch(r"\[\d\d:\d\d:\d\d\] 3/55 just-land on osbs-00: 17/50\n", err)


def test_a_disabled_progress_shows_nothing(capsys):
    bar = Progress(3, "evaluate", enabled=False)
    bar.update(2)
    bar.close()
    assert capsys.readouterr() == ("", "") and bar.done == 0
