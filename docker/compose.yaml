# Run with: docker compose -f docker/compose.yaml up --build
name: skyplan
services:
  skyplan:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: skyplan:latest
    ports:
      - "8080:8080"
    environment:
      SKYPLAN_ADDR: "0.0.0.0:8080"
      SKYPLAN_DATABASE_URL: "sqlite:///var/lib/skyplan/data/skyplan.db"
      SKYPLAN_LOG_FORMAT: "json"
      # Comma-separated bearer keys; leave empty for an open service.
      SKYPLAN_API_KEYS: "${SKYPLAN_API_KEYS:-}"
    volumes:
      - skyplan-data:/var/lib/skyplan/data
    healthcheck:
      test: ["CMD", "/usr/local/bin/skyplan", "healthcheck", "--url", "http://127.0.0.1:8080/healthz"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 5s
    restart: unless-stopped
    stop_grace_period: 30s

volumes:
  skyplan-data: {}
