"""``python -m calibkit.course``: build, release and grade the course (see
:mod:`calibkit.tooling.course`, where the commands live)."""

from calibkit.tooling.course import main

if __name__ == "__main__":
    raise SystemExit(main())
