# Same pins as pyproject.toml (tests/test_environment.py checks they agree).
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pip:
      - snakemake==9.27.1
      - pygments==2.21.0
      - pandas==3.1.2
      - pyarrow==26.0.1
      - numpy==2.4.6
      - scipy==1.17.1
      - trimesh==5.2.4
      - embreex==4.4.0.post1
      - manifold3d==3.5.5
      - rtree==1.4.1
      - shapely==2.2.0
      - clarabel==0.11.1
      - mlflow==3.18.0
      - matplotlib==3.11.2
      - jsonschema==4.26.0
      - pyyaml==6.0.4
      - tqdm==4.70.1
