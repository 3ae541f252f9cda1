# The documentation site: `pip install -e '.[docs]' && mkdocs build --strict` (CI) or `mkdocs serve` (live preview).
site_name: physlearn
site_description: Active physics learning on a Ray actor-learner
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Results:
      - Table 6.1, the world predictor: table-6-1.md
      - Table 6.2, catch pre-training: table-6-2.md
      - The comparison: comparison.md
      - Figure 6.3: figure-6-3.md
      - World-specific learning: world-gain.md
      - The ideal observer: observer.md
      - Judgements at people's budget: judgements.md
      - Speed: speed.md
  - Using physlearn:
      - Install: install.md
      - Commands and configs: commands.md
      - The environment for RL: environment.md
      - Trial data and predictors: predictor.md
      - The RQN agent and the loop: agent.md
      - Reports and the curiosity wrapper: reports.md
      - On a cluster: cluster.md
      - Reliability: reliability.md
  - Design:
      - Architecture: architecture.md
      - The world: world.md
      - Fidelity to Box2D: fidelity.md
      - The setup-conditioned learner: conditioned.md
      - The perceiving learner: perceiving.md
      - The experimenter: experimenter.md
  - API reference: api.md
  - Changelog: changelog.md
  - Measurement history: history.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 3
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
validation:
  links:
    anchors: warn
