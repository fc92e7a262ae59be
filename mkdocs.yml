# The documentation site: `make docs` builds it into site/ (tests/test_docs.py builds it with
# --strict, so every link, picture and API reference must resolve). Pages generated at build
# time by docs/hooks.py: index.md (the README), one page per registered env id (its class
# docstring), presets.md (the preset registry), bench-results.md and changelog.md.
site_name: ebvs-gym
site_description: >-
  Event-based visual servoing in MuJoCo: a UR10 with an eye-in-hand event camera, the paper's
  EBVS controller and Gymnasium environments for learning.
docs_dir: docs
site_dir: site
strict: true

exclude_docs: |
  hooks.py
  agents/

hooks:
  - docs/hooks.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [build/docs-src]   # the package as installed: written by docs/hooks.py
          options:
            docstring_style: google
            # The code's docstrings name grouped parameters ("width, height: ..."): not a
            # mistake to fail the build on.
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: false
            show_root_full_path: true
            show_submodules: false
            members_order: source
            filters: ["!^_"]
            heading_level: 2
            merge_init_into_class: true
            show_signature_annotations: false
            separate_signature: true

validation:
  omitted_files: info   # a page outside the nav still builds, its links still checked
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Environments:
      - envs/index.md
      - EBVSPick-v0: envs/EBVSPick-v0.md
      - EBVSReach-v0: envs/EBVSReach-v0.md
      - EBVSPick-v1: envs/EBVSPick-v1.md
      - EBVSReach-v1: envs/EBVSReach-v1.md
      - Config presets: presets.md
  - Guide:
      - Programs: cli.md
      - Results of the controller: results.md
      - Learning: learning.md
      - Perception beyond the paper: perception.md
      - "A harder world: texture, clutter, flicker": harder_world.md
      - Real recordings of shapes: real_shapes.md
      - Hand-eye alignment: alignment.md
      - Speed: speed.md
      - Scale-out: scale-out.md
      - Tests and mutation testing: testing.md
      - Trusting model files: trust.md
      - Architecture: design.md
  - API reference:
      - ebvs_gym: api/ebvs_gym.md
      - ebvs_gym.envs: api/envs.md
      - ebvs_gym.camera: api/camera.md
      - ebvs_gym.perception: api/perception.md
      - ebvs_gym.sim: api/sim.md
      - ebvs_gym.policies: api/policies.md
      - ebvs_gym.train: api/train.md
  - Benchmarks: bench-results.md
  - Changelog: changelog.md
