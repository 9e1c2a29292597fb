site_name: suspension_env
site_description: Vehicle suspension control research with classical controllers and learned policies on equal terms.
docs_dir: docs
site_dir: site
strict: true
nav:
  - Home: index.md
  - Install: install.md
  - Conventions: conventions.md
  - Physics: physics.md
  - Roads and metrics: roads_and_metrics.md
  - Environments: envs.md
  - Baselines: baselines.md
  - Agents: agents.md
  - Results: results.md
  - Scale-out on Ray: cluster.md
  - API reference:
      - suspension_env: api/suspension_env.md
      - baselines: api/baselines.md
      - agents: api/agents.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: false
            show_root_toc_entry: false
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
