"""FeaturePython document objects.  They keep their data in properties and call
the pure layers through cad/.  Proxy module and class names are part of saved
documents: never rename them."""
