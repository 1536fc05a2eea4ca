"""``flapsim explore``: the browser app (:mod:`flapsim.explore`) on http://127.0.0.1:PORT."""

from __future__ import annotations

from ..explore import ADDRESS, DEFAULT_PORT
from ..options import AUTO_MODES, MAX_MODES, MODE_RULE_FACTOR
from .common import (CommandError, add_mesh_options, add_parameter_options, count, mesh_of,
                     mode_count, parameters_of)

__all__ = ["add_parser", "run"]


def add_parser(sub) -> None:
    """Add ``explore`` to the subcommands.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``flapsim`` command's subcommands.
    """
    p = sub.add_parser("explore", help="the browser app: sliders, live wingbeats, a frequency "
                       "response (http://127.0.0.1:PORT)")
    add_parameter_options(p)
    add_mesh_options(p)
    p.add_argument("--modes", type=mode_count(1, MAX_MODES), default=1, metavar="N|auto",
                   help=f"wing modes of the flexible wing to start with, 1 to {MAX_MODES} "
                   f"(default 1), or auto: the modes below {MODE_RULE_FACTOR:g}x the flapping "
                   f"frequency")
    p.add_argument("--port", type=count(0, 65535), default=DEFAULT_PORT, metavar="N",
                   help=f"TCP port on {ADDRESS}, the only address it binds (default "
                   f"{DEFAULT_PORT}; 0: any free one, printed)")
    p.add_argument("--no-browser", action="store_true",
                   help="do not open the page in the system's browser, only print its address")


def run(args) -> int:
    """Serve the explorer until Ctrl-C.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        Exit status: 0, or 130 after Ctrl-C.
    """
    from ..explore.server import serve
    from ..explore.state import Design

    params = parameters_of(args)
    mesh, most = mesh_of(args)
    try:
        design = Design(params, formulation=args.formulation,
                        n_modes=args.modes if args.modes == AUTO_MODES else int(args.modes),
                        mesh=mesh, **({} if most is None else {"max_intervals": most}))
    except ValueError as error:
        raise CommandError(str(error)) from None
    return serve(design, port=args.port, open_browser=not args.no_browser)
