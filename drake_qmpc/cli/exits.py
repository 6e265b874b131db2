"""The exit codes of ``qmpc``."""

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143  # 128 + SIGTERM, as a shell reports a process killed by it
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE: stdout's reader closed it
