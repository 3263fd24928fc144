# The project on a standard ROS 2 Jazzy install (the official image), through the system-ROS
# path of scripts/setup.sh: rclpy, colcon and the message packages come from the image; the
# Python dependencies from requirements/python.txt (torch as its CPU build).
#
#   docker build -f docker/Dockerfile -t fish-robot .
#   docker run --rm fish-robot            # runs `make test`
#   docker run --rm fish-robot make demo
FROM ros:jazzy

RUN apt-get update && apt-get install -y --no-install-recommends \
        python3-venv python3-pip make \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /ws
COPY . /ws
# The image's Python is 3.12; torch 2.13.0 comes from the CPU wheel index there.
ENV PIP_EXTRA_INDEX_URL=https://download.pytorch.org/whl/cpu
SHELL ["/bin/bash", "-c"]
RUN source /opt/ros/jazzy/setup.bash && ./scripts/setup.sh
CMD ["/bin/bash", "-c", "source /opt/ros/jazzy/setup.bash && make test"]
