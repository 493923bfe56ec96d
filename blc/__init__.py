"""blc: a Behavior Language compiler that emits portable C."""
__version__ = "0.1.0"
