"""
Our simulation_interfaces (pip route) is the release 1.5.1: type hashes, constants, defaults.

The values are the release's own (its build's type hashes; the constants and defaults of its
definition files, which the hash does not cover), carried here so that a clone needs nothing
else. Message hashes are read as DDS announces them (a publisher's endpoint info), so a client
built against the real package matches ours; service and action hashes from the build's JSON.
"""

import json
import os

from ament_index_python.packages import get_package_share_directory
import pytest
import simulation_interfaces.action
import simulation_interfaces.msg
import simulation_interfaces.srv


HASHES = {
    'action/SimulateSteps':
        'RIHS01_f0837c898e1219cd73bf4c041feab41e8c533e8e1057e982744dba7b093467eb',
    'msg/Bounds':
        'RIHS01_e8624fe51f0f5548197542697d924c5699ac7198f1e4c68e50c3ca2af73f5b3f',
    'msg/EntityCategory':
        'RIHS01_43bdf7933fddf75f6970f7a8fe7078524355d821d390b3954bb46ac36c03dfe1',
    'msg/EntityFilters':
        'RIHS01_8e7b12e8ea062f14c55de4877221fe1b7cd9749665a7ad8a4ab855fc4b148303',
    'msg/EntityInfo':
        'RIHS01_3b9a2e7fa00f9a59d325b6e47904044c421561a385682027c7fc06c359806319',
    'msg/EntityState':
        'RIHS01_2e0464a85eb80a939025075d6c20761eca6a4cb9d6baf2c0ba373467c8b598d0',
    'msg/NamedPose':
        'RIHS01_b32da2a039b1840f605ec025b7991a18efacac662fac272818d1ae6e2b12bc27',
    'msg/Resource':
        'RIHS01_2bb1939cf80f8d2f284afba53cbec60b5ff33759bd39b714128ea8867a34c51a',
    'msg/Result':
        'RIHS01_cf43a306adff3337a0a47143d8f5689933bc70a30478f13b077dc1fe3bc5ad17',
    'msg/SimulationState':
        'RIHS01_bb9f87ccdd98fba113052a512d9801e84ce732d0a2b3c2b0cb281828de36e415',
    'msg/SimulatorFeatures':
        'RIHS01_8b101c8529bc0ea3dcf056078254768f39832b9ef0adaf93bd5cea96c0de3305',
    'msg/SpawnEntity':
        'RIHS01_94a349a865ccf673c18c080520299c88c3d8d5f4842ecf1482d6c997ac4b69f9',
    'msg/SpawnResult':
        'RIHS01_dbc277304b6c24bfb2a631cea8f52e2b005d583ec0a6c86b11613f5ce6486da1',
    'msg/Spawnable':
        'RIHS01_8c22025d840e7a05ab31ba56f998b06458b549a9744b4695be25b778829fc176',
    'msg/TagsFilter':
        'RIHS01_5c3efc51e8ed04c266c09cb4691ec95b964cd410558e01d8c83646b038826b45',
    'msg/WorldResource':
        'RIHS01_e3b65ecf904b9b115673e4a343c6aa3d28c19e185a71228faa64b783afcf2403',
    'srv/DeleteEntity':
        'RIHS01_ff7e96a5b83dc8e2bb34b8b034480028b3a24d9f8376b2c0590bac3704be3e28',
    'srv/GetAvailableWorlds':
        'RIHS01_ce5589b5523f2732d1969a3c5a7e6b17a387091df8190c62f78d7fdd1109e3e3',
    'srv/GetCurrentWorld':
        'RIHS01_79ed4e910e1b7a1c9f7950ff758bfba3535bf0dec669054e8af115a099724ddd',
    'srv/GetEntities':
        'RIHS01_cb90004c48cd50f37732fb008e22c34c261dd680a723bf0f85d8437ea4498bf7',
    'srv/GetEntitiesStates':
        'RIHS01_0a76170d0c1c90e1eaf805cfab78ea801d1f82df309a28c1f0fae4b570f19754',
    'srv/GetEntityBounds':
        'RIHS01_17be8d36231178a5eed0de0344b55c19975581627a9aec30a4fee9926a35deed',
    'srv/GetEntityInfo':
        'RIHS01_953b7ab6bfc35063f5c9a72463c6ce489baa10249a7fa510926d342a34b0d29e',
    'srv/GetEntityState':
        'RIHS01_749c91f2a2353d98367b64f2995a0f5842ce92a08ec1ffb3e185540a91557fb5',
    'srv/GetNamedPoseBounds':
        'RIHS01_59fa8dd2c68ba6771160cc66a628ac99fa95e2748fa0a43c2cc62a2e5f3f6fdc',
    'srv/GetNamedPoses':
        'RIHS01_c3d12ab920115bfd4733f6d20516adc3968fb438538540997c37e200e02b04e3',
    'srv/GetSimulationState':
        'RIHS01_3362dcebee4b1afebbf9c4beee5c79c1455385aded62092a892d61fde8644f30',
    'srv/GetSimulatorFeatures':
        'RIHS01_abb9439c8cf196722a469fb6c68b44b484f198c2a1356ac38849a29c2a20a794',
    'srv/GetSpawnables':
        'RIHS01_3bc0266bf8236058ff589c44512e013afe4f295427c39d44cff363d1c956bf36',
    'srv/LoadWorld':
        'RIHS01_f210682338f195f6f06191b46b20ec4992bddf485d33e2cffab2dd15341b4e3e',
    'srv/ResetSimulation':
        'RIHS01_4ce285d7ff9b8ac70dcc95161f32bf54c05a6f4b13427990e41ab40c36c39646',
    'srv/SetEntityInfo':
        'RIHS01_867fe2b6812f3e021859171f9b788560d66bb7079d640030baf6c0bb2dd2631e',
    'srv/SetEntityState':
        'RIHS01_ca210e7d2b66629ae133c8e1edf5246e618106d75c78ed0556c0e7a33c59ee5e',
    'srv/SetSimulationState':
        'RIHS01_a868b916dce49974f637ba252141258c4b07b0c06858b88af560e3eb6bfbcb30',
    'srv/SpawnEntities':
        'RIHS01_41703a359ee032bf4fc230f144f531705ba039a2e97edeae1f7997dd83b04857',
    'srv/SpawnEntity':
        'RIHS01_d4c086345d4194a5fc4c9ae45095736ca4062b5cdac4d06a42dec93d683e03cf',
    'srv/StepSimulation':
        'RIHS01_913fe0653690ce6bf8f09f316e6a626747012e9fca31e26719910d417aa8565c',
    'srv/UnloadWorld':
        'RIHS01_ac7f9a73df1b5b15015d854c5ac552b7726506e22f886c6792804f0b7f88b30b',
}
CONSTANTS = {
    'msg/Bounds': {
        'TYPE_BOX': 1,
        'TYPE_CONVEX_HULL': 2,
        'TYPE_EMPTY': 0,
        'TYPE_SPHERE': 3,
    },
    'msg/EntityCategory': {
        'CATEGORY_DYNAMIC_OBJECT': 4,
        'CATEGORY_HUMAN': 2,
        'CATEGORY_OBJECT': 0,
        'CATEGORY_ROBOT': 1,
        'CATEGORY_STATIC_OBJECT': 5,
    },
    'msg/Result': {
        'RESULT_FEATURE_UNSUPPORTED': 0,
        'RESULT_INCORRECT_STATE': 3,
        'RESULT_NOT_FOUND': 2,
        'RESULT_OK': 1,
        'RESULT_OPERATION_FAILED': 4,
    },
    'msg/SimulationState': {
        'STATE_LOADING_WORLD': 5,
        'STATE_NO_WORLD': 4,
        'STATE_PAUSED': 2,
        'STATE_PLAYING': 1,
        'STATE_QUITTING': 3,
        'STATE_STOPPED': 0,
    },
    'msg/SimulatorFeatures': {
        'AVAILABLE_WORLDS': 45,
        'DELETING': 1,
        'ENTITY_BOUNDS': 5,
        'ENTITY_BOUNDS_BOX': 6,
        'ENTITY_BOUNDS_CONVEX': 7,
        'ENTITY_CATEGORIES': 8,
        'ENTITY_INFO_GETTING': 12,
        'ENTITY_INFO_SETTING': 13,
        'ENTITY_STATE_GETTING': 10,
        'ENTITY_STATE_SETTING': 11,
        'ENTITY_TAGS': 4,
        'NAMED_POSES': 2,
        'POSE_BOUNDS': 3,
        'SIMULATION_RESET': 20,
        'SIMULATION_RESET_SPAWNED': 23,
        'SIMULATION_RESET_STATE': 22,
        'SIMULATION_RESET_TIME': 21,
        'SIMULATION_STATE_GETTING': 24,
        'SIMULATION_STATE_PAUSE': 26,
        'SIMULATION_STATE_SETTING': 25,
        'SPAWNABLES': 14,
        'SPAWNING': 0,
        'SPAWNING_ENTITIES': 50,
        'SPAWNING_RESOURCE_STRING': 9,
        'STEP_SIMULATION_ACTION': 33,
        'STEP_SIMULATION_MULTIPLE': 32,
        'STEP_SIMULATION_SINGLE': 31,
        'WORLD_INFO_GETTING': 44,
        'WORLD_LOADING': 40,
        'WORLD_RESOURCE_STRING': 41,
        'WORLD_TAGS': 42,
        'WORLD_UNLOADING': 43,
    },
    'msg/SpawnResult': {
        'INVALID_POSE': 109,
        'MISSING_ASSETS': 107,
        'NAMESPACE_INVALID': 105,
        'NAME_INVALID': 102,
        'NAME_NOT_UNIQUE': 101,
        'NO_RESOURCE': 104,
        'RESOURCE_PARSE_ERROR': 106,
        'UNSUPPORTED_ASSETS': 108,
        'UNSUPPORTED_FORMAT': 103,
    },
    'msg/TagsFilter': {
        'FILTER_MODE_ALL': 1,
        'FILTER_MODE_ANY': 0,
    },
    'srv/GetAvailableWorlds.Response': {
        'DEFAULT_SOURCES_FAILED': 101,
    },
    'srv/GetCurrentWorld.Response': {
        'NO_WORLD_LOADED': 101,
    },
    'srv/LoadWorld.Response': {
        'MISSING_ASSETS': 104,
        'NO_RESOURCE': 102,
        'RESOURCE_PARSE_ERROR': 103,
        'UNSUPPORTED_ASSETS': 105,
        'UNSUPPORTED_ELEMENTS': 106,
        'UNSUPPORTED_FORMAT': 101,
    },
    'srv/ResetSimulation.Request': {
        'SCOPE_ALL': 255,
        'SCOPE_DEFAULT': 0,
        'SCOPE_SPAWNED': 4,
        'SCOPE_STATE': 2,
        'SCOPE_TIME': 1,
    },
    'srv/SetEntityState.Response': {
        'INVALID_POSE': 101,
    },
    'srv/SetSimulationState.Response': {
        'ALREADY_IN_TARGET_STATE': 101,
        'INCORRECT_TRANSITION': 103,
        'STATE_TRANSITION_ERROR': 102,
    },
    'srv/SpawnEntities.Response': {
        'ENTITIES_SPAWN_FAILED': 150,
    },
    'srv/SpawnEntity.Response': {
        'INVALID_POSE': 109,
        'MISSING_ASSETS': 107,
        'NAMESPACE_INVALID': 105,
        'NAME_INVALID': 102,
        'NAME_NOT_UNIQUE': 101,
        'NO_RESOURCE': 104,
        'RESOURCE_PARSE_ERROR': 106,
        'UNSUPPORTED_ASSETS': 108,
        'UNSUPPORTED_FORMAT': 103,
    },
    'srv/UnloadWorld.Response': {
        'NO_WORLD_LOADED': 101,
    },
}
DEFAULTS = {
    'srv/StepSimulation.Request': {
        'steps': '1',
    },
}


def _type(name):
    """Return the Python class of 'msg/Name' (or 'srv/Name.Request' ...)."""
    kind, rest = name.split('/')
    base, _, part = rest.partition('.')
    cls = getattr(getattr(simulation_interfaces, kind), base)
    return getattr(cls, part) if part else cls


@pytest.mark.parametrize('name', sorted(n for n in HASHES if n.startswith('msg/')))
def test_message_hash_as_dds_announces_it(probe, name):
    """A publisher of each message type announces the release's RIHS01 hash."""
    topic = 'hash_' + name.split('/')[1].lower()
    probe.create_publisher(_type(name), topic, 1)
    (info,) = probe.get_publishers_info_by_topic(topic)
    assert str(info.topic_type_hash) == HASHES[name]


@pytest.mark.parametrize('name', sorted(n for n in HASHES if not n.startswith('msg/')))
def test_service_and_action_hashes(name):
    """The build's type description of each service and action has the release's hash."""
    share = get_package_share_directory('simulation_interfaces')
    with open(os.path.join(share, name + '.json')) as stream:
        description = json.load(stream)
    assert description['type_hashes'][0]['hash_string'] == HASHES[name]


@pytest.mark.parametrize('name', sorted(CONSTANTS))
def test_constants(name):
    """Every constant of the release, with its value."""
    cls = _type(name)
    assert {key: getattr(cls, key) for key in CONSTANTS[name]} == CONSTANTS[name]


def test_defaults():
    """The release's field defaults (StepSimulation steps = 1)."""
    for name, fields in DEFAULTS.items():
        value = _type(name)()
        for field, default in fields.items():
            assert str(getattr(value, field)) == default
