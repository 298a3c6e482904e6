//! Map persistence with sqlx through the `Any` driver, so the same code and
//! the same (portable: `TEXT`/`BIGINT`, `$N` placeholders, `ON CONFLICT`)
//! SQL serve the embedded SQLite file and a shared PostgreSQL (build with the
//! `postgres` feature and point `--database-url` at `postgres://…`).
//! Migrations live in `migrations/` and run at start-up.

use sqlx::any::{AnyPoolOptions, AnyRow};
use sqlx::migrate::MigrateDatabase;
use sqlx::{Any, AnyPool, Row};
use std::time::Duration;

/// One stored map.
#[derive(Debug, Clone, PartialEq)]
pub struct MapRecord {
    pub id: String,
    /// Hash of the uploader's API key, `""` for the open service.
    pub owner: String,
    pub name: String,
    /// The normalized map JSON (a `MapSpec`).
    pub spec: String,
    pub width: i64,
    pub height: i64,
    /// Upload time, milliseconds since the Unix epoch.
    pub created_ms: i64,
}

/// A map in a listing (no spec).
#[derive(Debug, Clone, PartialEq)]
pub struct MapSummaryRecord {
    pub id: String,
    pub name: String,
    pub width: i64,
    pub height: i64,
    pub created_ms: i64,
}

/// Position in a listing: maps strictly after this (newest first).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ListCursor {
    pub created_ms: i64,
    pub id: String,
}

/// The database handle (cheap to clone).
#[derive(Debug, Clone)]
pub struct Db {
    pool: AnyPool,
}

/// For `sqlite:` URLs, the file the URL names (`None` for in-memory databases).
pub fn sqlite_path(url: &str) -> Option<std::path::PathBuf> {
    let rest = url
        .strip_prefix("sqlite://")
        .or_else(|| url.strip_prefix("sqlite:"))?;
    let path = rest.split('?').next().unwrap_or("");
    if path.is_empty() || path == ":memory:" {
        return None;
    }
    Some(path.into())
}

impl Db {
    /// Connects to `url`, creating a SQLite file and its directory if missing,
    /// and runs the migrations.
    pub async fn connect(url: &str) -> anyhow::Result<Db> {
        sqlx::any::install_default_drivers();
        if let Some(path) = sqlite_path(url) {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| {
                    anyhow::anyhow!("cannot create database directory {}: {e}", dir.display())
                })?;
            }
            if !Any::database_exists(url).await? {
                Any::create_database(url).await?;
            }
        }
        let pool = AnyPoolOptions::new()
            .max_connections(8)
            .acquire_timeout(Duration::from_secs(5))
            .connect(url)
            .await
            .map_err(|e| anyhow::anyhow!("cannot open database {url}: {e}"))?;
        sqlx::migrate!("./migrations")
            .run(&pool)
            .await
            .map_err(|e| anyhow::anyhow!("database migration failed: {e}"))?;
        Ok(Db { pool })
    }

    /// Whether the database answers a trivial query.
    pub async fn ping(&self) -> Result<(), sqlx::Error> {
        sqlx::query("SELECT 1")
            .execute(&self.pool)
            .await
            .map(|_| ())
    }

    /// Stores a map; `false` when a map with this id already exists (nothing changes).
    pub async fn insert_map(&self, m: &MapRecord) -> Result<bool, sqlx::Error> {
        let done = sqlx::query(
            "INSERT INTO maps (id, owner, name, spec, width, height, created_ms) \
             VALUES ($1, $2, $3, $4, $5, $6, $7) ON CONFLICT (id) DO NOTHING",
        )
        .bind(&m.id)
        .bind(&m.owner)
        .bind(&m.name)
        .bind(&m.spec)
        .bind(m.width)
        .bind(m.height)
        .bind(m.created_ms)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() > 0)
    }

    /// The map `id` if `owner` owns it.
    pub async fn get_map(&self, owner: &str, id: &str) -> Result<Option<MapRecord>, sqlx::Error> {
        let row = sqlx::query(
            "SELECT id, owner, name, spec, width, height, created_ms FROM maps \
             WHERE id = $1 AND owner = $2",
        )
        .bind(id)
        .bind(owner)
        .fetch_optional(&self.pool)
        .await?;
        row.map(|r| record(&r)).transpose()
    }

    /// Up to `limit` of `owner`'s maps, newest first, after `cursor`.
    pub async fn list_maps(
        &self,
        owner: &str,
        cursor: Option<&ListCursor>,
        limit: u32,
    ) -> Result<Vec<MapSummaryRecord>, sqlx::Error> {
        let rows = match cursor {
            None => {
                sqlx::query(
                    "SELECT id, name, width, height, created_ms FROM maps WHERE owner = $1 \
                     ORDER BY created_ms DESC, id DESC LIMIT $2",
                )
                .bind(owner)
                .bind(i64::from(limit))
                .fetch_all(&self.pool)
                .await?
            }
            Some(c) => {
                sqlx::query(
                    "SELECT id, name, width, height, created_ms FROM maps WHERE owner = $1 \
                     AND (created_ms < $2 OR (created_ms = $2 AND id < $3)) \
                     ORDER BY created_ms DESC, id DESC LIMIT $4",
                )
                .bind(owner)
                .bind(c.created_ms)
                .bind(&c.id)
                .bind(i64::from(limit))
                .fetch_all(&self.pool)
                .await?
            }
        };
        rows.iter()
            .map(|r| {
                Ok(MapSummaryRecord {
                    id: r.try_get("id")?,
                    name: r.try_get("name")?,
                    width: r.try_get("width")?,
                    height: r.try_get("height")?,
                    created_ms: r.try_get("created_ms")?,
                })
            })
            .collect()
    }

    /// Deletes `owner`'s map `id`; `false` if there was none.
    pub async fn delete_map(&self, owner: &str, id: &str) -> Result<bool, sqlx::Error> {
        let done = sqlx::query("DELETE FROM maps WHERE id = $1 AND owner = $2")
            .bind(id)
            .bind(owner)
            .execute(&self.pool)
            .await?;
        Ok(done.rows_affected() > 0)
    }

    /// Closes the pool (waits for connections to be returned).
    pub async fn close(&self) {
        self.pool.close().await;
    }
}

fn record(r: &AnyRow) -> Result<MapRecord, sqlx::Error> {
    Ok(MapRecord {
        id: r.try_get("id")?,
        owner: r.try_get("owner")?,
        name: r.try_get("name")?,
        spec: r.try_get("spec")?,
        width: r.try_get("width")?,
        height: r.try_get("height")?,
        created_ms: r.try_get("created_ms")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(id: &str, owner: &str, created_ms: i64) -> MapRecord {
        MapRecord {
            id: id.into(),
            owner: owner.into(),
            name: format!("map {id}"),
            spec: "{}".into(),
            width: 10,
            height: 20,
            created_ms,
        }
    }

    #[test]
    fn sqlite_path_names_the_file() {
        assert_eq!(
            sqlite_path("sqlite://./data/skyplan.db?mode=rwc"),
            Some("./data/skyplan.db".into())
        );
        assert_eq!(sqlite_path("sqlite::memory:"), None);
        assert_eq!(sqlite_path("postgres://x/y"), None);
    }

    #[tokio::test]
    async fn creates_the_file_and_its_directory_and_keeps_owners_apart() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("nested/dir/maps.db");
        let url = format!("sqlite://{}", file.display());
        let db = Db::connect(&url).await.unwrap();
        assert!(file.exists());
        db.ping().await.unwrap();

        assert!(db.insert_map(&rec("a", "k1", 1)).await.unwrap());
        assert!(
            !db.insert_map(&rec("a", "k1", 2)).await.unwrap(),
            "duplicate id"
        );
        assert!(db.insert_map(&rec("b", "k1", 2)).await.unwrap());
        assert!(db.insert_map(&rec("c", "k2", 3)).await.unwrap());

        assert_eq!(db.get_map("k1", "a").await.unwrap().unwrap().created_ms, 1);
        assert!(db.get_map("k2", "a").await.unwrap().is_none());

        let page = db.list_maps("k1", None, 1).await.unwrap();
        assert_eq!(page.len(), 1);
        assert_eq!(page[0].id, "b");
        let cursor = ListCursor {
            created_ms: page[0].created_ms,
            id: page[0].id.clone(),
        };
        let rest = db.list_maps("k1", Some(&cursor), 10).await.unwrap();
        assert_eq!(
            rest.iter().map(|m| m.id.as_str()).collect::<Vec<_>>(),
            ["a"]
        );

        assert!(!db.delete_map("k2", "a").await.unwrap());
        assert!(db.delete_map("k1", "a").await.unwrap());
        assert!(db.get_map("k1", "a").await.unwrap().is_none());
        db.close().await;

        // Reopening runs the migrations again harmlessly and keeps the data.
        let db = Db::connect(&url).await.unwrap();
        assert!(db.get_map("k1", "b").await.unwrap().is_some());
    }
}
