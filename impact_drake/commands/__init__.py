"""The subcommands of `impact-drake`, one module each: `add_parser(sub)`, `run(args)`."""
