axes: &a [*a]
