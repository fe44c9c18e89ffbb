//! Zarr hierarchies behind a URL (feature `zarr-remote`): `s3://`, `gs://`, `az://`
//! (and `abfs://`, `adl://`) object stores and plain `http(s)://` servers, through the
//! object_store crate and zarrs' adapter for it.
//!
//! The same reader as for local folders runs over the remote store, so a level or a
//! sub-region fetches only the metadata documents and the chunks it needs (for
//! HTTP, object_store sends a HEAD and a GET for each; ranged GETs inside shards).
//!
//! Credentials and settings come from the environment, with object_store's names:
//! `AWS_ACCESS_KEY_ID`, `AWS_SECRET_ACCESS_KEY`, `AWS_REGION`, `AWS_ENDPOINT`,
//! `AWS_SKIP_SIGNATURE=true` (public buckets), `GOOGLE_SERVICE_ACCOUNT`,
//! `AZURE_STORAGE_ACCOUNT_NAME`, `AZURE_STORAGE_ACCOUNT_KEY`, … An `http://` URL allows
//! plain HTTP; every other scheme needs TLS.

use std::path::Path;
use std::sync::Arc;

use zarrs::storage::ReadableStorage;
use zarrs::storage::storage_adapter::async_to_sync::{
    AsyncToSyncBlockOn, AsyncToSyncStorageAdapter,
};
use zarrs_object_store::AsyncObjectStore;
use zarrs_object_store::object_store::{self, prefix::PrefixStore};

use super::zarr::{ZarrOptions, load_from_store};
use crate::{Volume, VolumeError};

/// Runs the object store's futures on a runtime owned by the store.
struct TokioBlockOn(tokio::runtime::Runtime);

impl AsyncToSyncBlockOn for TokioBlockOn {
    fn block_on<F: core::future::Future>(&self, future: F) -> F::Output {
        self.0.block_on(future)
    }
}

/// Settings for object_store read from the environment: the variables of the cloud
/// providers, lower-cased as object_store's configuration keys.
fn environment_options(url: &url::Url) -> Vec<(String, String)> {
    let mut options: Vec<(String, String)> = std::env::vars()
        .filter(|(k, _)| {
            ["AWS_", "GOOGLE_", "AZURE_"]
                .iter()
                .any(|prefix| k.starts_with(prefix))
        })
        .map(|(k, v)| (k.to_ascii_lowercase(), v))
        .collect();
    if url.scheme() == "http" {
        options.push(("allow_http".into(), "true".into()));
    }
    options
}

/// Reads the Zarr hierarchy at `url`, a level and region of it as for a local folder.
pub fn load_url(url: &str, options: &ZarrOptions) -> Result<Volume, VolumeError> {
    let name = Path::new(url);
    let err = |reason: String| VolumeError::header(name, format!("Zarr: {reason}"));
    let parsed = url::Url::parse(url).map_err(|e| err(format!("not a valid URL: {e}")))?;
    let (store, prefix) = object_store::parse_url_opts(&parsed, environment_options(&parsed))
        .map_err(|e| err(format!("cannot open the object store: {e}")))?;
    let store = PrefixStore::new(store, prefix);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| VolumeError::io(name, e))?;
    let store: ReadableStorage = Arc::new(AsyncToSyncStorageAdapter::new(
        Arc::new(AsyncObjectStore::new(store)),
        TokioBlockOn(runtime),
    ));
    load_from_store(name, store, options)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    use crate::VoxelData;

    /// A static file server on localhost that logs the paths it was asked for and
    /// answers `Range: bytes=a-b` with 206 as object stores expect.
    struct FileServer {
        server: Arc<tiny_http::Server>,
        log: Arc<Mutex<Vec<String>>>,
        thread: Option<std::thread::JoinHandle<()>>,
    }

    impl FileServer {
        fn serve(root: std::path::PathBuf) -> Self {
            let server = Arc::new(tiny_http::Server::http("127.0.0.1:0").unwrap());
            let log = Arc::new(Mutex::new(Vec::new()));
            let (s, l) = (server.clone(), log.clone());
            let thread = std::thread::spawn(move || {
                for request in s.incoming_requests() {
                    let key = request.url().trim_start_matches('/').to_owned();
                    l.lock()
                        .unwrap()
                        .push(format!("{} {key}", request.method()));
                    let Ok(bytes) = std::fs::read(root.join(&key)) else {
                        request.respond(tiny_http::Response::empty(404)).ok();
                        continue;
                    };
                    let range = request
                        .headers()
                        .iter()
                        .find(|h| h.field.equiv("Range"))
                        .and_then(|h| h.value.as_str().strip_prefix("bytes=").map(str::to_owned))
                        .and_then(|r| {
                            let (a, b) = r.split_once('-')?;
                            Some((a.parse::<usize>().ok()?, b.parse::<usize>().ok()?))
                        });
                    let response = match range {
                        Some((a, b)) => {
                            let b = b.min(bytes.len() - 1);
                            let header = format!("Content-Range: bytes {a}-{b}/{}", bytes.len());
                            tiny_http::Response::from_data(bytes[a..=b].to_vec())
                                .with_status_code(206)
                                .with_header(header.parse::<tiny_http::Header>().unwrap())
                        }
                        None => tiny_http::Response::from_data(bytes),
                    };
                    // Object stores need Content-Length: never chunked transfer.
                    request
                        .respond(response.with_chunked_threshold(usize::MAX))
                        .ok();
                }
            });
            Self {
                server,
                log,
                thread: Some(thread),
            }
        }

        fn url(&self, path: &str) -> String {
            let port = self.server.server_addr().to_ip().unwrap().port();
            format!("http://127.0.0.1:{port}/{path}")
        }

        fn requests(&self) -> Vec<String> {
            std::mem::take(&mut *self.log.lock().unwrap())
        }
    }

    impl Drop for FileServer {
        fn drop(&mut self) {
            self.server.unblock();
            self.thread.take().map(std::thread::JoinHandle::join);
        }
    }

    #[test]
    fn ome_zarr_over_http_reads_only_the_chunks_it_needs() {
        let root = std::env::temp_dir().join(format!("lumivox-zarr-http-{}", std::process::id()));
        std::fs::remove_dir_all(&root).ok();
        // 130 x 70 x 20 voxels in 64³ chunks: 3 x 2 x 1 chunks.
        let dims = [130u32, 70, 20];
        let n = dims.iter().map(|&d| d as usize).product::<usize>();
        let volume = Volume::new(
            dims,
            VoxelData::U16((0..n).map(|i| (i % 65521) as u16).collect()),
        )
        .unwrap()
        .with_geometry(
            glam::Vec3::new(0.5, 0.75, 2.0),
            glam::Vec3::new(-10.0, 4.0, 30.0),
            glam::Mat3::IDENTITY,
        )
        .unwrap();
        super::super::zarr::save(&volume, &root.join("image.ome.zarr")).unwrap();
        let server = FileServer::serve(root.clone());

        let url = server.url("image.ome.zarr");
        let whole = load_url(&url, &ZarrOptions::default()).unwrap();
        assert_eq!(whole.data(), volume.data());
        assert!(
            whole
                .world_from_voxel()
                .abs_diff_eq(volume.world_from_voxel(), 1e-5)
        );
        let chunk_gets = |log: &[String]| {
            log.iter()
                .filter(|r| r.starts_with("GET ") && r.contains("/0/c/"))
                .count()
        };
        let log = server.requests();
        assert_eq!(chunk_gets(&log), 6, "{log:?}");

        // x 70..100, y 10..20, all z: inside chunk (1, 0, 0) only.
        let part = load_url(
            &url,
            &ZarrOptions {
                region: Some([70..100, 10..20, 0..20]),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(part.dims(), [30, 10, 20]);
        assert_eq!(part.get(0, 0, 0), volume.get(70, 10, 0));
        assert_eq!(part.get(29, 9, 19), volume.get(99, 19, 19));
        let log = server.requests();
        assert_eq!(chunk_gets(&log), 1, "{log:?}");

        let e = load_url(&server.url("missing.zarr"), &ZarrOptions::default()).unwrap_err();
        assert!(e.to_string().contains("missing.zarr"), "{e}");
        drop(server);
        std::fs::remove_dir_all(&root).ok();
    }

    #[test]
    fn a_bad_url_is_an_error_naming_it() {
        let e = load_url("s3://", &ZarrOptions::default()).unwrap_err();
        assert!(e.to_string().contains("s3://"), "{e}");
        let e = load_url("nosuchscheme://x/y", &ZarrOptions::default()).unwrap_err();
        assert!(e.to_string().contains("object store"), "{e}");
    }
}
