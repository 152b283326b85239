//! Instance, physical device choice, logical device and queue; the validation layers and what
//! they say. Everything else on the GPU holds an `Arc<Context>`, so the device outlives it all.

use super::error::{vk_err, GpuError, GpuResult};
use ash::vk;
use std::ffi::{c_void, CStr};
use std::sync::Mutex;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// How to open the device.
#[derive(Debug, Clone, Default)]
pub struct ContextOptions {
    /// Index (as `vk-posetrack devices` lists them) or a substring of the name; `None`: the first
    /// discrete GPU, else the first other GPU, else a CPU device (lavapipe).
    pub device: Option<String>,
    /// Run the Khronos validation layers (with synchronisation validation) and record every
    /// warning and error they report.
    pub validation: bool,
}

/// One physical device as listed by `vk-posetrack devices`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DeviceInfo {
    pub index: usize,
    pub name: String,
    pub kind: String,
    pub api_version: String,
    pub driver: String,
    pub device_local_mib: u64,
    /// Why the device cannot run the engine, if it cannot.
    pub unsuitable: Option<String>,
    #[serde(skip)]
    pub limits: vk::PhysicalDeviceLimits,
    #[serde(skip)]
    rank: u32,
}

impl DeviceInfo {
    /// A device that runs on the CPU (lavapipe).
    pub fn is_cpu(&self) -> bool {
        self.kind == "CPU"
    }
}

impl std::fmt::Display for DeviceInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {} ({}, Vulkan {}, driver {}, {} MiB device-local)",
            self.index, self.name, self.kind, self.api_version, self.driver, self.device_local_mib
        )?;
        if let Some(why) = &self.unsuitable {
            write!(f, " -- unusable: {why}")?;
        }
        Ok(())
    }
}

/// Validation messages, written by the layer's callback.
#[derive(Default)]
struct Messages(Mutex<Vec<String>>);

/// Instance, device and queue, destroyed in reverse order on drop.
pub struct Context {
    pub device: ash::Device,
    /// Submitted to through [`Context::submit_and_wait`] only: the engine and the segmenters
    /// share it, `Context` is `Sync`, and Vulkan wants a queue's submissions serialised.
    queue: vk::Queue,
    queue_lock: Mutex<()>,
    pub queue_family: u32,
    pub physical: vk::PhysicalDevice,
    pub info: DeviceInfo,
    pub instance: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    messages: Box<Messages>,
    _entry: ash::Entry,
}

/// # Safety
/// Called by the validation layer with a valid callback-data pointer and the `Messages` pointer
/// given at messenger creation, which outlives the messenger.
unsafe extern "system" fn on_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: both pointers are valid for the duration of the call (see the function's contract).
    let (data, messages) = unsafe { (&*data, &*(user as *const Messages)) };
    let text = if data.p_message.is_null() {
        String::from("(no message)")
    } else {
        // SAFETY: the layer passes a NUL-terminated string.
        unsafe { CStr::from_ptr(data.p_message) }.to_string_lossy().into_owned()
    };
    eprintln!("vulkan validation ({severity:?}): {text}");
    if let Ok(mut m) = messages.0.lock() {
        m.push(text);
    }
    vk::FALSE
}

fn load_entry() -> GpuResult<ash::Entry> {
    // SAFETY: loading libvulkan runs its initialisers; the loader is a well-behaved system library.
    unsafe { ash::Entry::load() }.map_err(|e| GpuError::NoLoader(e.to_string()))
}

fn create_instance(entry: &ash::Entry, validation: bool) -> GpuResult<ash::Instance> {
    let app = vk::ApplicationInfo::default().application_name(c"vk-posetrack").api_version(vk::API_VERSION_1_1);
    let mut layers = Vec::new();
    let mut extensions = Vec::new();
    if validation {
        // SAFETY: plain query on a loaded entry.
        let available = unsafe { entry.enumerate_instance_layer_properties() }.map_err(vk_err("vkEnumerateInstanceLayerProperties"))?;
        if !available.iter().any(|l| l.layer_name_as_c_str() == Ok(VALIDATION_LAYER)) {
            return Err(GpuError::Unsupported(
                "validation requested but VK_LAYER_KHRONOS_validation is not installed \
                 (Debian/Ubuntu: `apt install vulkan-validationlayers`)"
                    .into(),
            ));
        }
        layers.push(VALIDATION_LAYER.as_ptr());
        extensions.push(ash::ext::debug_utils::NAME.as_ptr());
    }
    let sync = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&sync);
    let mut info =
        vk::InstanceCreateInfo::default().application_info(&app).enabled_layer_names(&layers).enabled_extension_names(&extensions);
    if validation {
        info = info.push_next(&mut features);
    }
    // SAFETY: the create info and everything it points to live until the call returns.
    unsafe { entry.create_instance(&info, None) }.map_err(|e| match e {
        vk::Result::ERROR_INCOMPATIBLE_DRIVER => {
            GpuError::NoDevice("no Vulkan driver is installed (vkCreateInstance: incompatible driver)".into())
        }
        e => vk_err("vkCreateInstance")(e),
    })
}

fn version(v: u32) -> String {
    format!("{}.{}.{}", vk::api_version_major(v), vk::api_version_minor(v), vk::api_version_patch(v))
}

/// Describes every physical device and says whether the engine can run on it.
fn describe(instance: &ash::Instance, devices: &[vk::PhysicalDevice]) -> Vec<DeviceInfo> {
    devices
        .iter()
        .enumerate()
        .map(|(index, &pd)| {
            // SAFETY: `pd` comes from this instance's enumeration.
            let (props, features, mem, families) = unsafe {
                (
                    instance.get_physical_device_properties(pd),
                    instance.get_physical_device_features(pd),
                    instance.get_physical_device_memory_properties(pd),
                    instance.get_physical_device_queue_family_properties(pd),
                )
            };
            let (kind, rank) = match props.device_type {
                vk::PhysicalDeviceType::DISCRETE_GPU => ("discrete GPU", 0),
                vk::PhysicalDeviceType::INTEGRATED_GPU => ("integrated GPU", 1),
                vk::PhysicalDeviceType::VIRTUAL_GPU => ("virtual GPU", 2),
                vk::PhysicalDeviceType::CPU => ("CPU", 3),
                _ => ("other", 4),
            };
            let device_local_mib = mem.memory_heaps[..mem.memory_heap_count as usize]
                .iter()
                .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
                .map(|h| h.size >> 20)
                .sum();
            let mut missing = Vec::new();
            if props.api_version < vk::API_VERSION_1_1 {
                missing.push("Vulkan 1.1");
            }
            if features.shader_int64 == 0 {
                missing.push("shaderInt64");
            }
            if features.shader_float64 == 0 {
                missing.push("shaderFloat64");
            }
            // raster reduces each subgroup's box and counts before its shared atomics, and may
            // queue its front faces a subgroup at a time (ballots).
            let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
            if props.api_version >= vk::API_VERSION_1_1 {
                let mut p2 = vk::PhysicalDeviceProperties2::default().push_next(&mut subgroup);
                // SAFETY: a Vulkan 1.1 device of this instance; `p2` chains only `subgroup`.
                unsafe { instance.get_physical_device_properties2(pd, &mut p2) };
            }
            let arithmetic = vk::SubgroupFeatureFlags::BASIC | vk::SubgroupFeatureFlags::ARITHMETIC | vk::SubgroupFeatureFlags::BALLOT;
            if !subgroup.supported_operations.contains(arithmetic) || !subgroup.supported_stages.contains(vk::ShaderStageFlags::COMPUTE) {
                missing.push("subgroup arithmetic and ballots in compute shaders");
            }
            if !families.iter().any(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE)) {
                missing.push("a compute queue");
            }
            DeviceInfo {
                index,
                name: props.device_name_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
                kind: kind.into(),
                api_version: version(props.api_version),
                driver: format!("{:#x}", props.driver_version),
                device_local_mib,
                unsuitable: (!missing.is_empty()).then(|| format!("lacks {}", missing.join(", "))),
                limits: props.limits,
                rank,
            }
        })
        .collect()
}

/// Lists the Vulkan devices of this machine.
pub fn list_devices() -> GpuResult<Vec<DeviceInfo>> {
    let entry = load_entry()?;
    let instance = create_instance(&entry, false)?;
    // SAFETY: the instance is valid; it is destroyed right after the query.
    let devices = unsafe { instance.enumerate_physical_devices() }.map_err(vk_err("vkEnumeratePhysicalDevices"));
    let out = devices.map(|d| describe(&instance, &d));
    // SAFETY: no object created from this instance is alive.
    unsafe { instance.destroy_instance(None) };
    out
}

/// Picks a device by index or name substring, or the best-ranked suitable one.
fn choose(infos: &[DeviceInfo], want: Option<&str>) -> GpuResult<usize> {
    if infos.is_empty() {
        return Err(GpuError::NoDevice("no Vulkan device found".into()));
    }
    let listing = || infos.iter().map(|i| format!("\n  {i}")).collect::<String>();
    let pick = match want {
        Some(w) => match w.parse::<usize>() {
            Ok(i) => infos.get(i).ok_or_else(|| GpuError::NoDevice(format!("no Vulkan device {i}; the devices are:{}", listing())))?,
            Err(_) => infos
                .iter()
                .find(|i| i.name.to_lowercase().contains(&w.to_lowercase()))
                .ok_or_else(|| GpuError::NoDevice(format!("no Vulkan device named like `{w}`; the devices are:{}", listing())))?,
        },
        None => infos
            .iter()
            .filter(|i| i.unsuitable.is_none())
            .min_by_key(|i| (i.rank, i.index))
            .ok_or_else(|| GpuError::NoDevice(format!("no usable Vulkan device; the devices are:{}", listing())))?,
    };
    match &pick.unsuitable {
        Some(why) => Err(GpuError::Unsupported(format!("Vulkan device {} ({}) {why}", pick.index, pick.name))),
        None => Ok(pick.index),
    }
}

impl Context {
    pub fn new(opts: &ContextOptions) -> GpuResult<Context> {
        let entry = load_entry()?;
        let instance = create_instance(&entry, opts.validation)?;
        // From here on, `Partial` destroys what exists if a later step fails.
        let mut partial = Partial { instance: Some(instance), debug: None };
        let instance = partial.instance.as_ref().expect("just set");
        let messages = Box::<Messages>::default();
        if opts.validation {
            let du = ash::ext::debug_utils::Instance::new(&entry, instance);
            let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR)
                // Validation findings only: the loader's general notices (other drivers' manifests, say) are
                // not about this program.
                .message_type(vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION)
                .pfn_user_callback(Some(on_message))
                .user_data(&*messages as *const Messages as *mut c_void);
            // SAFETY: `messages` is boxed and lives in the Context, which destroys the messenger first.
            let m = unsafe { du.create_debug_utils_messenger(&info, None) }.map_err(vk_err("vkCreateDebugUtilsMessengerEXT"))?;
            partial.debug = Some((du, m));
        }
        // SAFETY: valid instance.
        let physicals = unsafe { instance.enumerate_physical_devices() }.map_err(vk_err("vkEnumeratePhysicalDevices"))?;
        let infos = describe(instance, &physicals);
        let index = choose(&infos, opts.device.as_deref())?;
        let physical = physicals[index];
        // SAFETY: `physical` belongs to this instance.
        let families = unsafe { instance.get_physical_device_queue_family_properties(physical) };
        let queue_family =
            families.iter().position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE)).expect("describe() checked for a compute queue")
                as u32;
        if families[queue_family as usize].timestamp_valid_bits == 0 {
            eprintln!("note: this device's compute queue has no timestamps; stage times will read 0");
        }
        let priorities = [1.0];
        let queues = [vk::DeviceQueueCreateInfo::default().queue_family_index(queue_family).queue_priorities(&priorities)];
        let features = vk::PhysicalDeviceFeatures::default().shader_int64(true).shader_float64(true);
        let info = vk::DeviceCreateInfo::default().queue_create_infos(&queues).enabled_features(&features);
        // SAFETY: the create info lives until the call returns; features were checked in describe().
        let device = unsafe { instance.create_device(physical, &info, None) }.map_err(vk_err("vkCreateDevice"))?;
        // SAFETY: queue 0 of the family was requested above.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let (instance, debug) = (partial.instance.take().expect("set"), partial.debug.take());
        Ok(Context {
            device,
            queue,
            queue_lock: Mutex::new(()),
            queue_family,
            physical,
            info: infos[index].clone(),
            instance,
            debug,
            messages,
            _entry: entry,
        })
    }

    /// Submits `cbs` signalling `fence`, waits for it and resets it.
    ///
    /// # Safety
    /// The command buffers are fully recorded, belong to this device and are not pending; `fence`
    /// is unsignalled and no other submission uses it.
    pub unsafe fn submit_and_wait(&self, cbs: &[vk::CommandBuffer], fence: vk::Fence) -> GpuResult<()> {
        let submit = [vk::SubmitInfo::default().command_buffers(cbs)];
        {
            // A poisoned lock guards nothing broken: the queue holds no host state.
            let _queue = self.queue_lock.lock().unwrap_or_else(|p| p.into_inner());
            // SAFETY: the caller's promises, and the lock serialises the queue.
            unsafe { self.device.queue_submit(self.queue, &submit, fence) }.map_err(vk_err("vkQueueSubmit"))?;
        }
        // SAFETY: the fence belongs to this device; it is reset only after the wait.
        unsafe {
            let waited = self.device.wait_for_fences(&[fence], true, u64::MAX).map_err(vk_err("vkWaitForFences"));
            self.device.reset_fences(&[fence]).map_err(vk_err("vkResetFences"))?;
            waited
        }
    }

    /// The validation messages reported since the last call (empty without validation).
    pub fn take_validation_messages(&self) -> Vec<String> {
        self.messages.0.lock().map(|mut m| std::mem::take(&mut *m)).unwrap_or_default()
    }

    /// Nanoseconds per timestamp tick.
    pub fn timestamp_period(&self) -> f64 {
        self.info.limits.timestamp_period as f64
    }
}

/// What `Context::new` has made so far, destroyed if it does not finish.
struct Partial {
    instance: Option<ash::Instance>,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
}

impl Drop for Partial {
    fn drop(&mut self) {
        if let Some((du, m)) = self.debug.take() {
            // SAFETY: the messenger was made from this instance and nothing uses it.
            unsafe { du.destroy_debug_utils_messenger(m, None) };
        }
        if let Some(i) = self.instance.take() {
            // SAFETY: nothing else was created from it.
            unsafe { i.destroy_instance(None) };
        }
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: every object made from the device holds an Arc<Context>, so none is alive now.
        unsafe {
            let _ = self.device.device_wait_idle();
            self.device.destroy_device(None);
            if let Some((du, m)) = self.debug.take() {
                du.destroy_debug_utils_messenger(m, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}
