"""``python -m spaceplane_env.dynamics``: print the trim table of the 16 design points."""

from .plant import trim_table
from .trim import format_trim_table

if __name__ == "__main__":
    print(format_trim_table(trim_table()))
