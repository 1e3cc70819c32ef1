"""MinMax multiple-TSP routing: SOM, 2-opt, MinMax local search."""
