site_name: drake_servo
site_description: Visual servoing of parallel robots on Drake's systems framework
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  font: false
# Data and scripts kept beside the pages, not pages themselves.
exclude_docs: |
  *.py
  *.json
  figures/*.dot
# Every page must be in the nav, every link must resolve: warnings fail the strict build.
validation:
  omitted_files: warn
  not_found: warn
  unrecognized_links: warn
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - Ports of the loop: ports.md
  - The control laws: laws.md
  - Conventions: conventions.md
  - Robots:
      - Gough-Stewart: robots/gough-stewart.md
      - Par4: robots/par4.md
      - H4: robots/h4.md
      - I4R: robots/i4r.md
      - I4L: robots/i4l.md
      - Orthoglide: robots/orthoglide.md
      - Space: robots/space.md
  - Analyses:
      - Limb noise: noise.md
      - Robustness: robustness.md
      - Stability maps: stability.md
      - Domain of convergence: convergence.md
      - Which legs to watch: leg_sets.md
      - Monte Carlo studies: montecarlo.md
      - Identification:
          - identification.md
          - Pose-and-joint (2.44): identification_pose_joint.md
          - Joint-invariant (3.75–3.77): identification_joint_invariant.md
          - Nacelle (4.26–4.31): identification_nacelle.md
          - From rendered images: identification_rendered.md
  - The dynamic plant:
      - dynamics.md
      - Friction and the gain: friction.md
      - How fast a robot can be servoed: servo_speed.md
  - Rendered camera:
      - rendering.md
      - How much anti-aliasing the loops need: supersampling.md
  - Omnidirectional camera:
      - omni.md
      - Stability maps of the omni files: stability_omni.md
  - Watching a run: visualization.md
  - Speed: speed.md
  - Command line: cli.md
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
  - pymdownx.highlight
