type: object
additionalProperties: false
description: MLflow tracking (sqlite backend under results/)
properties:
  enabled: {type: boolean, default: true, description: log runs to MLflow}
  db: {type: string, default: results/mlflow.db, description: sqlite database file (relative to the working directory)}
  experiment: {type: string, minLength: 1, default: phygrasp, description: MLflow experiment name}
