# GitLab CI: gate a merge on navigation runs. Copy to .gitlab-ci.yml.
# The JUnit report appears in the merge request's test summary; the logs are artifacts.
navigation:
  image: rust:latest
  script:
    - cargo install --locked --path . --root "$CI_PROJECT_DIR/.tracksim"
    - export PATH="$CI_PROJECT_DIR/.tracksim/bin:$PATH"
    - tracksim check worlds/lab.toml worlds/corridor.toml worlds/circle.toml worlds/line.toml worlds/positioning.toml worlds/waypoints.toml --seeds 0..4 --plant kinematic,physics --junit tracksim-junit.xml --logs tracksim-logs
  artifacts:
    when: always
    paths:
      - tracksim-logs/
    reports:
      junit: tracksim-junit.xml
