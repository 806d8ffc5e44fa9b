"""What a run is built from, as host data: the particle sets, the medium and the method's
configuration, walls and layers, source zones and point sources, probes, presets, and the one
declaration of a domain (domain.FieldScene)."""
