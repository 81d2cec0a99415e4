# GitHub Actions: gate a merge on navigation runs. Copy to .github/workflows/tracksim.yml.
# The suite: six worlds, seeds 0-3, on the ideal and the physics plant; every run's log is
# kept as an artifact, and the JUnit report shows each run as a test in the checks view.
name: tracksim
on: [push, pull_request]
jobs:
  navigation:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - name: Build tracksim
        run: cargo install --locked --path . --root "$HOME/.local"
      - name: Navigation suite
        run: |
          export PATH="$HOME/.local/bin:$PATH"
          tracksim check worlds/lab.toml worlds/corridor.toml worlds/circle.toml \
            worlds/line.toml worlds/positioning.toml worlds/waypoints.toml \
            --seeds 0..4 --plant kinematic,physics \
            --junit tracksim-junit.xml --logs tracksim-logs
      - name: Publish the JUnit report
        if: always()
        uses: mikepenz/action-junit-report@v5
        with:
          report_paths: tracksim-junit.xml
      - name: Keep the logs
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: tracksim-logs
          path: tracksim-logs/
