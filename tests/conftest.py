"""The whole suite: Ctrl-C reaches the commands the tests start, however pytest was started.

A shell starts a background job (``pytest &``, ``nohup ... &``) with SIGINT
ignored, and an ignored signal stays ignored across ``exec``: every ``fosmc``
command a test starts would then ignore the SIGINT that the Ctrl-C tests send
(the sweep ran to its end with status 0). A handled signal is reset to its
default by ``exec``, so handling SIGINT here gives each child Python's own
KeyboardInterrupt again, as from a terminal.
"""

import signal

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
