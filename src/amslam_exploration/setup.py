from setuptools import find_packages, setup

package_name = 'amslam_exploration'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    package_data={package_name: ['checkpoints/*.pt', 'checkpoints/*.json', 'checkpoints/*.npz']},
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='amslam developers',
    maintainer_email='amslam-dev@users.noreply.github.com',
    description='Exploration policies (random, multimodal transformer) and action augmentation, and exploration_node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'exploration_node = amslam_exploration.exploration_node:main',
        ],
    },
)
