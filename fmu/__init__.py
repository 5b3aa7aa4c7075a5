"""The FMI 2.0 co-simulation adapter: ``OffshoreCrane.fmu`` over ``crane_model`` (no physics here)."""
