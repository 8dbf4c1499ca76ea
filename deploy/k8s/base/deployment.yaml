apiVersion: apps/v1
kind: Deployment
metadata:
  name: graspd
  labels:
    app.kubernetes.io/name: graspd
    app.kubernetes.io/component: server
spec:
  replicas: 2
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: graspd
      app.kubernetes.io/component: server
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: graspd
        app.kubernetes.io/component: server
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      # > preStop sleep (5 s) + GRASPD_SHUTDOWN_GRACE (15 s) + some slack for the abort.
      terminationGracePeriodSeconds: 30
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 65532
        runAsGroup: 65532
        fsGroup: 65532
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: graspd
              app.kubernetes.io/component: server
      containers:
        - name: graspd
          # Built from the repository's Dockerfile; overlays pin their own (`images:`).
          image: ghcr.io/example/graspd:0.1.0
          imagePullPolicy: IfNotPresent
          args: ["serve"]
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: http
              containerPort: 8080
              protocol: TCP
          envFrom:
            - configMapRef:
                name: graspd-config
            - secretRef:
                name: graspd-secrets
          # Required (not optional): without the Secret or its key the pod does not start,
          # rather than serving without authentication.
          env:
            - name: GRASPD_API_KEY
              valueFrom:
                secretKeyRef:
                  name: graspd-secrets
                  key: GRASPD_API_KEY
          # Start-up includes opening the store and the preload.
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 2
            failureThreshold: 60
          # Readiness = the gRPC health service (it follows /readyz: NOT_SERVING while
          # shutting down). A grpc probe takes a port number, not a name.
          readinessProbe:
            grpc:
              port: 50051
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          lifecycle:
            # Keep serving while the endpoint removal reaches every proxy and client, then
            # SIGTERM starts the graceful shutdown. The sleep action needs no shell
            # (Kubernetes >= 1.30).
            preStop:
              sleep:
                seconds: 5
          resources:
            requests:
              cpu: "1"
              memory: 768Mi
            limits:
              cpu: "2"
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            runAsNonRoot: true
            runAsUser: 65532
            runAsGroup: 65532
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: tmp
              mountPath: /tmp
      volumes:
        # Upload staging (GRASPD_STAGING_DIR): the largest upload (GRASPD_MAX_MESH_BYTES,
        # 512M by default) times the concurrent uploads must fit.
        - name: tmp
          emptyDir:
            sizeLimit: 2Gi
