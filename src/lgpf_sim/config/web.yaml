# The live web view (ros2 run lgpf_sim web_view; lgpf-up --web; sim.launch.py web:=true).
# K and the arena come from swarm.yaml.
/**:
  ros__parameters:
    host: 127.0.0.1        # loopback: only this machine opens the page
    port: 8080
    push_period: 0.2       # s between state updates pushed to each open page
    history_seconds: 600.0 # completion history in the chart
