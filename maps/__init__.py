"""Maps the project makes itself (generated office floors), shipped as gridplan.data."""
